#version 330 core

in vec3 in_Position;
in vec3 in_Normal;

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;

out vec3 ex_WorldPos;
out vec3 ex_Normal;

void main(void)
{
    vec4 pw = M * vec4(in_Position, 1.0);
    ex_WorldPos = pw.xyz;
    ex_Normal = (M * vec4(in_Normal, 0.0)).xyz;   // a direction: w = 0
    gl_Position = P * V * pw;
}
