#version 330 core

in vec3 Position_worldspace;
in vec3 Normal_worldspace;

out vec3 color;

uniform vec3 u_cam_pos;   // camera position, worldspace; the light sits there
uniform vec3 albedo;

void main(){
    vec3 LightColor = vec3(1, 1, 1);
    float pi = 3.14159265;

    // Normal of the computed fragment, in worldspace
    vec3 n = normalize(Normal_worldspace);
    // Direction of the light (from the fragment to the light)
    vec3 l = normalize(u_cam_pos - Position_worldspace);
    // Cosine of the angle between the normal and the light direction, clamped above 0
    float cosTheta = clamp(dot(n, l), 0, 1);

    color = albedo / pi * LightColor * cosTheta;
}
