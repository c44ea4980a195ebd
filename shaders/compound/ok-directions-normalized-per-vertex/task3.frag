#version 330 core
in vec3 vNormal;
in vec3 vToLight;

uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    // interpolation shortens both vectors: normalize again
    vec3 n = normalize(vNormal);
    vec3 l = normalize(vToLight);
    fragColor = vec4(diffuseColor / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
