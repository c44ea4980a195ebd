#version 410 core

in vec3 v_worldPos;
in vec3 v_worldNormal;

uniform vec3 u_cam_pos;   // world space; the light sits at the camera

out vec4 o_color;

const float PI = 3.14159265;
const vec3 kDiffuse = vec3(0.8, 0.35, 0.2);
const vec3 kLight = vec3(1.0);
const float kShininess = 64.0;

void main()
{
    vec3 N = normalize(v_worldNormal);
    vec3 L = normalize(u_cam_pos - v_worldPos);
    vec3 V = L;                      // eye and light coincide
    vec3 H = normalize(L + V);

    vec3 diffuse = kDiffuse / PI * kLight * max(dot(N, L), 0.0);
    // a bit of shine looks nicer
    vec3 spec = 0.3 * kLight * pow(max(dot(N, H), 0.0), kShininess);
    o_color = vec4(diffuse + spec, 1.0);
}
