#version 330 core

layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;

out vec3 FragPos;
out vec4 vNormal;   // w = 0, it's a direction

void main()
{
    vec4 p = V * M * vec4(aPos, 1.0);
    FragPos = p.xyz;
    vNormal = transpose(inverse(V * M)) * vec4(aNormal, 0.0);
    gl_Position = P * p;
}
