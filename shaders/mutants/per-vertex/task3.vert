#version 330 core

in vec3 in_position;
in vec3 in_normal;

uniform mat4 modelMatrix;
uniform mat4 viewMatrix;
uniform mat4 projectionMatrix;
uniform vec3 viewPos;

out vec3 vColor;

#define PI 3.14159265359

const vec3 diffuseColor = vec3(0.9, 0.55, 0.25);
const vec3 lightIntensity = vec3(1.0);

void main()
{
    vec4 worldPos = modelMatrix * vec4(in_position, 1.0);
    vec3 N = normalize(mat3(transpose(inverse(modelMatrix))) * in_normal);
    vec3 L = normalize(viewPos - worldPos.xyz);
    // lighting per vertex is cheaper
    vColor = diffuseColor / PI * lightIntensity * max(dot(N, L), 0.0);
    gl_Position = projectionMatrix * viewMatrix * worldPos;
}
