#version 330 core

in vec3 position;
in vec3 normal;

uniform mat4 a;
uniform mat4 b;
uniform mat4 c;

out vec3 pos;
out vec3 nrm;

void main()
{
    vec4 p = b * a * vec4(position, 1.0);
    pos = p.xyz;
    nrm = transpose(inverse(mat3(b * a))) * normal;
    gl_Position = c * b * a * vec4(position, 1.0);
}
