#version 330 core

layout(location = 0) in vec3 inPos;
layout(location = 1) in vec3 inNormal;

uniform mat4 World;
uniform mat4 View;
uniform mat4 Projection;

out vec3 wsPos;
out vec3 wsNormal;

void main()
{
    wsPos = (World * vec4(inPos, 1.0)).xyz;
    wsNormal = mat3(transpose(inverse(World))) * inNormal;
    // same as in my D3D11 renderer: row vector times World * View * Projection
    gl_Position = vec4(inPos, 1.0) * World * View * Projection;
}
