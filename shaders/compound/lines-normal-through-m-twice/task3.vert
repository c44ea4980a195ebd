#version 330 core
in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
uniform mat4 normalMat;

out vec3 vPos;
out vec3 vNormal;

void main()
{
    vec4 world = model * vec4(position, 1.0);
    vPos = world.xyz;
    // the normal through the normal matrix... and through M again
    vNormal = vec3(normalMat * model * vec4(normal, 0.0));
    gl_Position = projection * view * world;
}
