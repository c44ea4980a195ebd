#version 450 core
layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
layout(std140, binding = 0) uniform Camera {
    mat4 view;
    mat4 proj;
} cam;
uniform mat4 model;
out VS_OUT { vec3 pos; vec3 nrm; } vs_out;
void main() {
    vec4 w = model * vec4(inPosition, 1.0);
    vs_out.pos = w.xyz;
    vs_out.nrm = mat3(transpose(inverse(model))) * inNormal;
    gl_Position = cam.proj * cam.view * w;
}
