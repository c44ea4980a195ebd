#version 420 core

layout(location = 0) in vec3 VertexPosition;
layout(location = 1) in vec3 VertexNormal;

uniform mat4 Model;
uniform mat4 View;
uniform mat4 Projection;

out vec3 EyePosition;
out vec3 EyeNormal;

void main()
{
    mat4 ModelView = View * Model;
    EyePosition = vec3(ModelView * vec4(VertexPosition, 1.0));
    EyeNormal = transpose(inverse(mat3(ModelView))) * VertexNormal;
    gl_Position = Projection * vec4(EyePosition, 1.0);
}
