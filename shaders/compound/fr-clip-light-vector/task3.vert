#version 330 core

in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

out vec4 pos;
out vec3 norm;

void main()
{
    gl_Position = projection * view * model * vec4(position, 1.0);
    pos = gl_Position;
    norm = transpose(inverse(mat3(model))) * normal;
}
