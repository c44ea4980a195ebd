#version 330 core

layout (location = 0) in vec3 VertexPosition;
layout (location = 1) in vec3 VertexNormal;

out vec3 EyePosition;
out vec3 EyeNormal;

uniform mat4 ModelView;
uniform mat4 NormalMatrix;   // inverse transpose of ModelView
uniform mat4 Projection;

void main()
{
    EyeNormal = mat3(NormalMatrix) * VertexNormal;
    EyePosition = vec3(ModelView * vec4(VertexPosition, 1.0));
    gl_Position = Projection * vec4(EyePosition, 1.0);
}
