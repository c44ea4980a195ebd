#version 410 core

in vec3 world_pos;
in vec3 world_nrm;

uniform vec3 light_pos;
uniform vec3 diffuse_color;
uniform vec3 light_color;

out vec4 frag_color;

void main()
{
    vec3 n = normalize(world_nrm);
    vec3 to_light = light_pos - world_pos;
    float ndotl = max(dot(n, to_light), 0.0);
    frag_color = vec4(diffuse_color * light_color * ndotl, 1.0);
}
