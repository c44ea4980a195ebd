#version 330 core

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;   // FIXME comes out garbage from my Matrix class, use my own below

out vec3 worldPos;
out vec3 worldNormal;

// perspective, fov 60 deg, aspect 1, near 0.1, far 100 (eq. 4; GLSL is column major!)
const float f = 1.7320508;   // 1 / tan(30 deg)
const mat4 myProjection = mat4(
    f,   0.0, 0.0,        0.0,
    0.0, f,   0.0,        0.0,
    0.0, 0.0, -1.002002,  -1.0,
    0.0, 0.0, -0.2002002, 0.0);

void main()
{
    vec4 wp = model * vec4(position, 1.0);
    worldPos = wp.xyz;
    worldNormal = transpose(inverse(mat3(model))) * normal;
    gl_Position = myProjection * view * wp;
}
