#version 330 core

layout(location = 0) in vec3 vertexPosition_modelspace;
layout(location = 2) in vec3 vertexNormal_modelspace;

out vec3 Position_worldspace;
out vec3 Normal_worldspace;

uniform mat4 MVP;
uniform mat4 M;

void main(){
    gl_Position = MVP * vec4(vertexPosition_modelspace, 1);

    // Position of the vertex, in worldspace : M * position
    Position_worldspace = (M * vec4(vertexPosition_modelspace, 1)).xyz;

    // Normal of the vertex (the object only rotates, so this should be fine?)
    Normal_worldspace = vertexNormal_modelspace;
}
