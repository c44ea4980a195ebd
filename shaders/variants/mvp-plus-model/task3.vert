#version 330 core

// Input vertex data, different for all executions of this shader.
layout(location = 0) in vec3 vertexPosition_modelspace;
layout(location = 1) in vec3 vertexNormal_modelspace;

// Output data ; will be interpolated for each fragment.
out vec3 Position_worldspace;
out vec3 Normal_worldspace;

// Values that stay constant for the whole mesh.
uniform mat4 MVP;
uniform mat4 M;

void main(){
    // Output position of the vertex, in clip space : MVP * position
    gl_Position = MVP * vec4(vertexPosition_modelspace, 1);

    // Position of the vertex, in worldspace : M * position
    Position_worldspace = (M * vec4(vertexPosition_modelspace, 1)).xyz;

    // Normal of the vertex, in worldspace (inverse transpose in case M has a scale)
    Normal_worldspace = transpose(inverse(mat3(M))) * vertexNormal_modelspace;
}
