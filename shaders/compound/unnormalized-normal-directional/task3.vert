#version 330 core

layout (location = 0) in vec3 VertexPosition;
layout (location = 1) in vec3 VertexNormal;

uniform mat4 ModelViewMatrix;
uniform mat4 ProjectionMatrix;

out vec3 Position;
out vec3 Normal;

void main()
{
    mat3 NormalMatrix = transpose(inverse(mat3(ModelViewMatrix)));
    Normal = NormalMatrix * VertexNormal;
    Position = vec3(ModelViewMatrix * vec4(VertexPosition, 1.0));
    gl_Position = ProjectionMatrix * vec4(Position, 1.0);
}
