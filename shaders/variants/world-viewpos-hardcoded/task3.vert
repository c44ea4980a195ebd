#version 330 core

in vec3 in_position;
in vec3 in_normal;

uniform mat4 modelMatrix;
uniform mat4 viewMatrix;
uniform mat4 projectionMatrix;

out vec3 fragPos;
out vec3 fragNormal;

void main()
{
    vec4 worldPos = modelMatrix * vec4(in_position, 1.0);
    fragPos = worldPos.xyz;
    fragNormal = mat3(transpose(inverse(modelMatrix))) * in_normal;
    gl_Position = projectionMatrix * viewMatrix * worldPos;
}
