#version 330 core

layout(location = 0) in vec3 vertex;
layout(location = 1) in vec3 normal;

uniform mat4 modelMatrix;
uniform mat4 viewMatrix;
uniform mat4 projMatrix;
uniform vec3 lightPos;        // world space
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 vertexColor;

void main()
{
    vec4 worldPos = modelMatrix * vec4(vertex, 1.0);
    vec3 n = normalize(mat3(transpose(inverse(modelMatrix))) * normal);
    vec3 l = normalize(lightPos - worldPos.xyz);
    float lambert = max(dot(n, l), 0.0);
    vertexColor = vec4(diffuseColor * lightColor * lambert, 1.0);
    gl_Position = projMatrix * viewMatrix * worldPos;
}
