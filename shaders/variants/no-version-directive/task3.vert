// vertex shader -- #version is added by the framework

layout(location = 0) in vec3 vertex;
layout(location = 1) in vec3 normal;

uniform mat4 PVM;  // projection * view * model
uniform mat4 MV;   // view * model

out vec3 p_eye;
out vec3 n_eye;

void main()
{
    p_eye = (MV * vec4(vertex, 1.0)).xyz;
    n_eye = transpose(inverse(mat3(MV))) * normal;
    gl_Position = PVM * vec4(vertex, 1.0);
}
