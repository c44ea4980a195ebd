#version 400 core

in vec3 VertexPosition;
in vec3 VertexNormal;

uniform mat4 ModelMatrix;
uniform mat4 ViewMatrix;
uniform mat4 ProjectionMatrix;

out vec3 Position;
out vec3 Normal;

void main()
{
    vec4 worldPosition = ModelMatrix * vec4(VertexPosition, 1.0);
    Position = worldPosition.xyz;
    Normal = normalize(transpose(inverse(mat3(ModelMatrix))) * VertexNormal);
    gl_Position = ProjectionMatrix * worldPosition;
}
