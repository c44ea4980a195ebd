#version 450 core
in VS_OUT { vec3 pos; vec3 nrm; } fs_in;
layout(std140, binding = 0) uniform Camera {
    mat4 view;
    mat4 proj;
} cam;
layout(location = 0) out vec4 outColor;
void main() {
    vec3 camPos = inverse(cam.view)[3].xyz;   // light at the camera
    vec3 n = normalize(fs_in.nrm);
    vec3 l = normalize(camPos - fs_in.pos);
    vec3 albedo = vec3(0.7, 0.2, 0.2);
    outColor = vec4(albedo / 3.14159265 * max(dot(n, l), 0.0) * 2.0, 1.0);
}
