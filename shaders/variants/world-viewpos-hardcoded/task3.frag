#version 330 core

in vec3 fragPos;
in vec3 fragNormal;

uniform vec3 viewPos;  // camera position in world space (light is here too)

out vec4 outColor;

#define PI 3.14159265359

// material and light, fixed
const vec3 diffuseColor = vec3(0.9, 0.55, 0.25);
const vec3 lightIntensity = vec3(1.0);

void main()
{
    vec3 N = normalize(fragNormal);
    vec3 L = normalize(viewPos - fragPos);
    vec3 radiance = diffuseColor / PI * lightIntensity * max(dot(N, L), 0.0);
    outColor = vec4(radiance, 1.0);
}
