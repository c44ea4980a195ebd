#version 330 core

in vec3 worldPosition;
in vec3 worldNormal;

uniform vec3 lightPosition;
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPosition - worldPosition);
    // lambert: color * light * cos(theta)
    fragColor = vec4(diffuseColor * lightColor * max(dot(n, l), 0.0), 1.0);
}
