#version 330 core

layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;

out vec3 posView;
out vec3 normalWorld;

void main()
{
    vec4 p = V * M * vec4(aPos, 1.0);
    posView = p.xyz;
    normalWorld = transpose(inverse(mat3(M))) * aNormal;
    gl_Position = P * p;
}
