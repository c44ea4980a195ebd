#version 120

varying vec3 worldPosition;
varying vec3 worldNormal;

uniform vec3 lightPosition;
uniform vec3 diffuseColor;
uniform vec3 lightColor;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPosition - worldPosition);
    gl_FragColor = vec4(diffuseColor / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
