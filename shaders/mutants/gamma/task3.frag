#version 450 core

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;

layout(location = 3) uniform vec3 light_position;
layout(location = 4) uniform vec3 color;
layout(location = 5) uniform vec3 light_color;

layout(location = 0) out vec4 frag_color;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(world_normal);
    vec3 l = normalize(light_position - world_position);
    vec3 radiance = color / PI * light_color * max(dot(n, l), 0.0);
    // gamma correction for the monitor
    frag_color = vec4(pow(radiance, vec3(1.0 / 2.2)), 1.0);
}
