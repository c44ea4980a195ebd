#version 330 core

in vec3 pos;
in vec3 nrm;

out vec4 col;

void main()
{
    vec3 kd = vec3(0.6, 0.8, 0.3);
    vec3 n = normalize(nrm);
    vec3 l = normalize(-pos);
    col = vec4(kd / 3.14159265 * max(dot(n, l), 0.0), 1.0);
}
