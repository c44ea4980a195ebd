#version 330 core

in vec3 position;
in vec3 normal;

uniform mat4 world;
uniform mat4 view;
uniform mat4 proj;

out vec3 p;
out vec3 n;

void main()
{
    vec4 pw = world * vec4(position, 1.0);
    p = pw.xyz;
    n = transpose(inverse(mat3(world))) * normal;
    gl_Position = proj * view * pw;
}
