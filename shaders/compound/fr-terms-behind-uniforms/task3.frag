#version 330 core

in vec3 worldPosition;
in vec3 worldNormal;

uniform vec3 lightPosition;
uniform vec3 diffuseColor;
uniform vec3 lightColor;
uniform float ambientStrength;
uniform vec3 specularColor;
uniform float shininess;

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPosition - worldPosition);
    vec3 ambient = ambientStrength * diffuseColor * lightColor;
    vec3 diffuse = diffuseColor / PI * lightColor * max(dot(n, l), 0.0);
    vec3 h = l;  // the viewer sits at the light
    vec3 specular = specularColor * lightColor * pow(max(dot(n, h), 0.0), shininess);
    fragColor = vec4(ambient + diffuse + specular, 1.0);
}
