#version 450 core

layout(location = 0) in vec3 inPos;
layout(location = 1) in vec3 inNormal;

layout(std140, binding = 0) uniform Transforms {
    mat4 model;
    mat4 view;
    mat4 projection;
};

layout(location = 0) out vec3 outWorldPos;
layout(location = 1) flat out vec3 outWorldNormal;   // the faces are flat anyway

void main()
{
    vec4 world = model * vec4(inPos, 1.0);
    outWorldPos = world.xyz;
    outWorldNormal = normalize(mat3(transpose(inverse(model))) * inNormal);
    gl_Position = projection * view * world;
}
