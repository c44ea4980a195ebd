#version 330 core

in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

out vec3 worldPosition;
out vec3 worldNormal;

void main()
{
    vec4 p_world = model * vec4(position, 1.0);
    worldPosition = p_world.xyz;
    worldNormal = transpose(inverse(mat3(model))) * normal;

    vec4 clip = projection * view * p_world;
    // perspective divide, eq. (2) -> normalized device coordinates, w is used up
    gl_Position = vec4(clip.xyz / clip.w, 0.0);
}
