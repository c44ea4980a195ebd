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
    // rotate the normal along with the object
    worldNormal = mat3(model) * normal;
    gl_Position = projection * view * p_world;
}
