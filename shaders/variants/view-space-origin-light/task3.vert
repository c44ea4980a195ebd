#version 330 core

layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;

uniform mat4 M;
uniform mat4 V;
uniform mat4 P;

out vec3 posView;     // view space
out vec3 normalView;  // view space

void main()
{
    mat4 MV = V * M;
    vec4 p = MV * vec4(aPos, 1.0);
    posView = p.xyz;
    // inverse transpose of the model-view matrix for the normal
    normalView = transpose(inverse(mat3(MV))) * aNormal;
    gl_Position = P * p;
}
