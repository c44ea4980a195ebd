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
    fragPos = (modelMatrix * vec4(in_position, 1.0)).xyz;
    fragNormal = mat3(transpose(inverse(modelMatrix))) * in_normal;
    // our math library is row major, so multiply from the left
    gl_Position = vec4(in_position, 1.0) * projectionMatrix * viewMatrix * modelMatrix;
}
