#version 330 core

in vec3 p;
in vec3 n;

uniform vec3 eyePos;  // camera = light
uniform vec3 f_r;     // lambert BRDF, c_d / pi (divided on the CPU)
uniform vec3 E_L;     // light irradiance

out vec4 L_o;

void main()
{
    vec3 N = normalize(n);
    vec3 l = normalize(eyePos - p);
    // eq. (7)
    L_o = vec4(f_r * E_L * max(dot(N, l), 0.0), 1.0);
}
