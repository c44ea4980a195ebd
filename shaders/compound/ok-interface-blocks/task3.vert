#version 410 core
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_projection;

out VertexData {
    vec3 position;   // world space
    vec3 normal;     // world space
} vs_out;

void main()
{
    vec4 world = u_model * vec4(in_position, 1.0);
    vs_out.position = world.xyz;
    vs_out.normal = transpose(inverse(mat3(u_model))) * in_normal;
    gl_Position = u_projection * u_view * world;
}
