#version 330 core

in vec3 v_position;
in vec3 v_normal;

uniform vec3 u_light_pos;
uniform vec3 u_color;
uniform vec3 u_light_color;

out vec4 out_color;

void main()
{
    // TODO lighting
    out_color = vec4(u_color, 1.0);
}
