#version 330 core

// Task 3 with matrices named by letter only: A projects, B places the object, C is the camera.

in vec3 position;
in vec3 normal;

uniform mat4 matA;
uniform mat4 matB;
uniform mat4 matC;

out vec3 worldPosition;
out vec3 worldNormal;

void main()
{
    vec4 world = matB * vec4(position, 1.0);
    worldPosition = world.xyz;
    worldNormal = transpose(inverse(mat3(matB))) * normal;
    gl_Position = matA * matC * world;
}
