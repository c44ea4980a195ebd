#version 330 core

// our math lib is row major -> tell GLSL instead of transposing on the CPU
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

in vec3 position;
in vec3 normal;

out vec3 p_world;
out vec3 n_world;

void main()
{
    vec4 p = model * vec4(position, 1.0);
    p_world = p.xyz;
    n_world = inverse(transpose(mat3(model))) * normal;
    gl_Position = camera.P * camera.V * p;
}
