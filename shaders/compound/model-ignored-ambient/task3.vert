#version 430 core

in vec3 in_position;
in vec3 in_normal;

uniform mat4 modelMatrix;
uniform mat4 viewMatrix;
uniform mat4 projectionMatrix;

out vec3 pass_position;
out vec3 pass_normal;

void main()
{
    // TODO: modelMatrix for the animation
    pass_position = in_position;
    pass_normal = in_normal;
    gl_Position = projectionMatrix * viewMatrix * vec4(in_position, 1.0);
}
