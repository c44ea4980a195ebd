#version 330 core

layout(std140, row_major) uniform Camera
{
    mat4x3 V;
    mat4 P;
    vec3 position;
} camera;

layout(std140, row_major) uniform Object
{
    mat4x3 M;
    mat4 PVM;
} object;

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;

out vec3 a_position;
out vec3 a_normal;

void main()
{
    a_position = object.M * vec4(v_position, 1.0);   // mat4x3 * vec4 -> vec3, world space
    a_normal = inverse(transpose(mat3(object.M))) * v_normal;
    gl_Position = object.PVM * vec4(v_position, 1.0);
}
