#version 330 core

// Assignment 3, task 3: reference vertex shader.
// Maps object space -> world space (M) -> view space (V) -> clip space (P), see Figure 1,
// and hands world-space position and normal to the fragment shader for shading (sec. 3.2).

in vec3 position;   // object-space vertex position
in vec3 normal;     // object-space surface normal

uniform mat4 model;       // M: object -> world (sec. 3.1.3)
uniform mat4 view;        // V: world -> view, eq. (5) and (6)
uniform mat4 projection;  // P: view -> clip, eq. (3) and (4)

out vec3 worldPosition;
out vec3 worldNormal;

void main()
{
    // a point in homogeneous coordinates has w = 1, eq. (1)
    vec4 p_world = model * vec4(position, 1.0);
    worldPosition = p_world.xyz;

    // normals transform with the upper 3x3 of the inverse transpose of M (sec. 3.1.3)
    mat3 normalMatrix = transpose(inverse(mat3(model)));
    worldNormal = normalMatrix * normal;

    // clip-space position P V M p; the GPU divides by w afterwards, eq. (2)
    gl_Position = projection * view * p_world;
}
