#version 330 core
#define VARYING in
#define PI 3.14159265358979

VARYING vec3 vPosition;
VARYING vec3 vNormal;

uniform vec3 lightPosition;   // world space
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

void main()
{
    vec3 n = normalize(vNormal);
    vec3 l = normalize(lightPosition - vPosition);
    fragColor = vec4(diffuseColor / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
