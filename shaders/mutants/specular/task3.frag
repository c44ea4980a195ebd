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
    Light light;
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
    vec3 v = normalize(camera.position - p_world);
    vec3 h = normalize(l + v);

    vec3 diffuse = albedo / pi * light.color * max(dot(n, l), 0.0);
    vec3 specular = 0.5 * light.color * pow(max(dot(n, h), 0.0), 32.0);
    color = vec4(diffuse + specular, 1.0);
}
