#version 330 core

in vec3 p;
in vec3 n;

uniform vec3 eyePos;
uniform vec3 f_r;     // c_d / pi
uniform vec3 E_L;

out vec4 L_o;

const vec3 lightPos = vec3(2.0, 3.0, 5.0);  // light somewhere above the scene

void main()
{
    vec3 N = normalize(n);
    vec3 l = normalize(lightPos - p);
    L_o = vec4(f_r * E_L * max(dot(N, l), 0.0), 1.0);
}
