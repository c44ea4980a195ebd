#version 330 core
// tomdalling-style: "camera" is projection * view; the normal matrix is a plain "N"
layout(location = 0) in vec3 vert;
layout(location = 1) in vec3 vertNormal;

uniform mat4 camera;   // P * V
uniform mat4 model;
uniform mat4 N;        // transpose(inverse(model)), computed on the CPU

out vec3 fragPos;
out vec3 fragNormal;

void main() {
    vec4 world = model * vec4(vert, 1.0);
    fragPos = world.xyz;
    fragNormal = mat3(N) * vertNormal;
    gl_Position = camera * world;
}
