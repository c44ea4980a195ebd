#version 330 core

// Lambertian shading with a point light at the camera

in vec3 worldPosition;
in vec3 worldNormal;

uniform vec3 lightPosition;
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPosition - worldPosition)
    vec3 f_r = diffuseColor / PI;
    fragColor = vec4(f_r * lightColor * max(dot(n, l), 0.0), 1.0);
}
