#version 330 core

in vec3 in_Vertex;
in vec3 in_Normal;

uniform mat4 model, view, projection;

out vec3 P_w;
out vec3 N_w;

void main()
{
    P_w = (model * vec4(in_Vertex, 1.0)).xyz;
    N_w = transpose(inverse(mat3(model))) * in_Normal;  // already unit length in the mesh
    gl_Position = projection * view * vec4(P_w, 1.0);
}
