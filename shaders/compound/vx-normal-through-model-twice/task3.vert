#version 330 core

in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
uniform mat4 normalMat;  // transpose(inverse(model)), set by the application

out vec3 worldPosition;
out vec3 worldNormal;

void main()
{
    vec4 p_world = model * vec4(position, 1.0);
    worldPosition = p_world.xyz;
    worldNormal = vec3(normalMat * model * vec4(normal, 0.0));
    gl_Position = projection * view * p_world;
}
