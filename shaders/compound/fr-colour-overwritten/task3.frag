#version 330 core

in vec3 worldPosition;
in vec3 worldNormal;

uniform vec3 lightPosition;
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 color;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPosition - worldPosition);
    color = vec4(diffuseColor / PI * lightColor * max(dot(n, l), 0.0), 1.0);
    // debugging left in: overwrites the shading
    color = vec4(0.3, 0.3, 0.3, 1.0);
}
