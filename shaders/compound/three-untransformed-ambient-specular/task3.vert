#version 450 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;

layout(location = 0) uniform mat4 model;
layout(location = 1) uniform mat4 view;
layout(location = 2) uniform mat4 projection;

layout(location = 0) out vec3 frag_position;
layout(location = 1) out vec3 frag_normal;

void main()
{
    vec4 world_position = model * vec4(position, 1.0);
    frag_position = world_position.xyz;
    frag_normal = normal;   // TODO normal matrix
    gl_Position = projection * view * world_position;
}
