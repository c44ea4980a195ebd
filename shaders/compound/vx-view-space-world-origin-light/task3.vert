#version 330 core

layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;

out vec3 normalView;
out vec3 toLightView;  // meant: towards the light at the camera

void main()
{
    vec4 p = V * M * vec4(aPos, 1.0);
    normalView = transpose(inverse(mat3(V * M))) * aNormal;
    // the light, in view space: but (0, 0, 0, 1) seen through V is the world origin, not the camera
    vec3 lightView = (V * vec4(0.0, 0.0, 0.0, 1.0)).xyz;
    toLightView = lightView - p.xyz;
    gl_Position = P * p;
}
