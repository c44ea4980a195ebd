#version 330 core

in vec3 P_w;
in vec3 N_w;

uniform vec3 camera_position;
uniform vec3 Kd;
uniform vec3 LightRGB;
uniform float PI;

out vec4 FragColor;

void main()
{
    vec3 l = normalize(camera_position - P_w);
    vec3 f_r = Kd * (1.0 / PI);
    FragColor = vec4(f_r * LightRGB * max(dot(N_w, l), 0.0), 1.0);
}
