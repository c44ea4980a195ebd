#version 330 core

in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

out vec3 worldPos;
out vec3 worldNormal;

void main()
{
    vec4 p = model * vec4(position, 1.0);
    worldPos = p.xyz;
    worldNormal = normalize(transpose(inverse(mat3(model))) * normal);
    gl_Position = projection * view * p;
}
