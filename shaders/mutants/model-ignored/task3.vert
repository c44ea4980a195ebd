#version 450 core

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) uniform mat4 model;
layout(location = 1) uniform mat4 view;
layout(location = 2) uniform mat4 projection;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;

void main()
{
    world_position = in_position;
    world_normal = in_normal;
    gl_Position = projection * view * vec4(in_position, 1.0);
}
