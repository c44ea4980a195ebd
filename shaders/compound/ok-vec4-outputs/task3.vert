#version 330 core
layout(location = 0) in vec3 vertexPosition;
layout(location = 1) in vec3 vertexNormal;

uniform mat4 modelMatrix;
uniform mat4 viewMatrix;
uniform mat4 projectionMatrix;

out vec4 worldPosition;   // w = 1
out vec4 worldNormal;     // a direction: only xyz means something

void main()
{
    worldPosition = modelMatrix * vec4(vertexPosition, 1.0);
    worldNormal = transpose(inverse(modelMatrix)) * vec4(vertexNormal, 0.0);
    gl_Position = projectionMatrix * viewMatrix * worldPosition;
}
