#version 330 core

in vec3 vPos;
in vec3 vNormal;

uniform vec3 lightPosition;  // the camera's position, world space
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(vNormal);
    vec3 d = lightPosition - vPos;
    float r2 = dot(d, d);
    vec3 l = normalize(d);
    // a point light's irradiance falls off with the square of the distance
    vec3 E = lightColor / r2;
    fragColor = vec4(diffuseColor / PI * E * max(dot(n, l), 0.0), 1.0);
}
