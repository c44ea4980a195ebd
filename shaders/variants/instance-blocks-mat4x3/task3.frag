#version 330 core

layout(std140, row_major) uniform Camera
{
    mat4x3 V;
    mat4 P;
    vec3 position;
} camera;

in vec3 a_position;
in vec3 a_normal;

layout(location = 0) out vec4 color;

const float pi = 3.14159265358979;
const vec3 c_d = vec3(0.7, 0.7, 0.2);
const vec3 E_L = vec3(1.0);

void main()
{
    vec3 n = normalize(a_normal);
    vec3 l = normalize(camera.position - a_position);
    color = vec4(c_d / pi * E_L * max(dot(n, l), 0.0), 1.0);
}
