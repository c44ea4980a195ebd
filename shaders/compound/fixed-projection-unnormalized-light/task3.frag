#version 330 core

in vec3 worldPos;
in vec3 worldNormal;

uniform vec3 lightPos;
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = lightPos - worldPos;          // direction to the light
    float cosTheta = max(dot(n, l), 0.0);
    fragColor = vec4(diffuseColor / PI * lightColor * cosTheta, 1.0);
}
