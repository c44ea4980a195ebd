#version 330 core

layout(location = 0) in vec3 vertexPosition_modelspace;
layout(location = 1) in vec3 vertexNormal_modelspace;

out vec3 Position_worldspace;
out vec3 Normal_worldspace;

uniform mat4 MVP;
uniform mat4 M;

void main(){
    gl_Position = MVP * vec4(vertexPosition_modelspace, 1);
    Position_worldspace = (M * vec4(vertexPosition_modelspace, 1)).xyz;
    // Normal of the vertex
    Normal_worldspace = vertexNormal_modelspace;
}
