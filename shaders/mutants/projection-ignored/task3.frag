#version 330 core

in vec3 fPos;
in vec3 fNormal;

uniform vec3 lightPos;     // light position in eye space
uniform vec3 objectColor;
uniform vec3 lightColor;

out vec4 fColor;

const float M_PI = 3.14159265358979;

void main()
{
    vec3 N = normalize(fNormal);
    vec3 L = normalize(lightPos - fPos);
    vec3 Lo = objectColor / M_PI * lightColor * max(dot(N, L), 0.0);
    fColor = vec4(Lo, 1.0);
}
