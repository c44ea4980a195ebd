#version 330 core

in vec3 P_w;
in vec3 N_w;

uniform vec3 camera_position;
uniform vec3 Kd;        // diffuse reflectance c_d
uniform vec3 LightRGB;  // irradiance E_L
uniform float PI;       // set from the app

out vec4 FragColor;

void main()
{
    vec3 n = normalize(N_w);
    vec3 l = normalize(camera_position - P_w);
    vec3 f_r = Kd * (1.0 / PI);
    FragColor = vec4(f_r * LightRGB * max(dot(n, l), 0.0), 1.0);
}
