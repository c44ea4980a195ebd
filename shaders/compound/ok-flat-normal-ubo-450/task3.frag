#version 450 core

layout(location = 0) in vec3 inWorldPos;
layout(location = 1) flat in vec3 inWorldNormal;

layout(std140, binding = 1) uniform Light {
    vec3 lightPosition;   // world space, at the camera
    vec3 lightColor;
    vec3 diffuseColor;
};

layout(location = 0) out vec4 outColor;

void main()
{
    const float PI = 3.14159265358979;
    vec3 n = normalize(inWorldNormal);   // unit length already, normalize anyway
    vec3 l = normalize(lightPosition - inWorldPos);
    outColor = vec4(diffuseColor / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
