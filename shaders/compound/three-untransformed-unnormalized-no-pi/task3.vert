#version 410 core

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;

uniform mat4 model_matrix;
uniform mat4 view_matrix;
uniform mat4 projection_matrix;

out vec3 world_pos;
out vec3 world_nrm;

void main()
{
    world_pos = (model_matrix * vec4(position, 1.0)).xyz;
    world_nrm = normal;
    gl_Position = projection_matrix * view_matrix * vec4(world_pos, 1.0);
}
