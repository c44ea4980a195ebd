#version 330 core

struct Camera
{
    mat4 V;
    mat4 P;
    vec3 position;
};

struct Light
{
    vec3 position;
    vec3 color;
};

layout(std140, row_major) uniform Scene
{
    Camera camera;
    mat4 model;
    Light light;   // light.position == camera.position
    vec3 albedo;
};

in vec3 p_world;
in vec3 n_world;

out vec4 color;

const float pi = 3.14159265358979;

void main()
{
    vec3 n = normalize(n_world);
    vec3 l = normalize(light.position - p_world);
    // eq. (7)
    color = vec4(albedo / pi * light.color * max(dot(n, l), 0.0), 1.0);
}
