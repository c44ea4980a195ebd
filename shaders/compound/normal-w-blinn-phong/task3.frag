#version 330 core

in vec3 v_world_pos;
in vec3 v_normal;

uniform vec3 u_light_pos;     // world space (= camera)
uniform vec3 u_eye_pos;
uniform vec3 u_color;
uniform vec3 u_light_color;

out vec4 out_color;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(v_normal);
    vec3 l = normalize(u_light_pos - v_world_pos);
    vec3 v = normalize(u_eye_pos - v_world_pos);
    vec3 h = normalize(l + v);

    vec3 diffuse = u_color / PI * u_light_color * max(dot(n, l), 0.0);
    float spec = pow(max(dot(n, h), 0.0), 16.0);
    out_color = vec4(diffuse + 0.25 * spec * u_light_color, 1.0);
}
