#version 330 core

in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

out vec3 vPos;
out vec3 vNormal;

void main()
{
    vPos = position;
    vNormal = normal;
    gl_Position = projection * view * model * vec4(position, 1.0);
}
