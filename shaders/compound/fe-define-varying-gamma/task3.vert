#version 330 core
// The course's shared header style: one macro per storage qualifier, so that the same
// declarations read as outputs here and as inputs in the fragment shader.
#define VARYING out
#define ATTRIBUTE in

ATTRIBUTE vec3 position;
ATTRIBUTE vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

VARYING vec3 vPosition;   // world space
VARYING vec3 vNormal;     // world space

void main()
{
    vec4 world = model * vec4(position, 1.0);
    vPosition = world.xyz;
    vNormal = transpose(inverse(mat3(model))) * normal;
    gl_Position = projection * view * world;
}
