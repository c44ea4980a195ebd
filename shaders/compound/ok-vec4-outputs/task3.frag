#version 330 core
in vec4 worldPosition;
in vec4 worldNormal;

uniform vec3 lightPosition;   // world space
uniform vec4 diffuseColor;
uniform vec4 lightColor;

out vec4 fragColor;

void main()
{
    vec3 n = normalize(worldNormal.xyz);
    vec3 l = normalize(lightPosition - worldPosition.xyz);
    float cosTheta = max(dot(n, l), 0.0);
    fragColor = vec4(diffuseColor.rgb * lightColor.rgb * cosTheta / 3.14159265, 1.0);
}
