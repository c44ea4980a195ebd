#version 330 core

in vec3 position;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

out vec3 viewPos;

void main()
{
    vec4 p = view * model * vec4(position, 1.0);
    viewPos = p.xyz;
    gl_Position = projection * p;
}
