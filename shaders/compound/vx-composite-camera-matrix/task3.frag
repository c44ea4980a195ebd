#version 330 core

in vec3 v_position;
in vec3 v_normal;

uniform vec3 u_diffuse;      // c_d
uniform vec3 u_light_color;  // E_L

out vec4 out_color;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(v_normal);
    vec3 l = normalize(-v_position);  // the light sits at the camera: the origin of camera space
    out_color = vec4(u_diffuse / PI * u_light_color * max(dot(n, l), 0.0), 1.0);
}
