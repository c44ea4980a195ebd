#version 410 core
in vec3 v_Position;
in vec3 v_Normal;

uniform vec3 u_LightPos;     // world space, same as the eye
uniform vec3 u_Color;
uniform vec3 u_LightColor;

layout(location = 0) out vec4 fragColor;

const float PI = 3.1415926;

void main() {
    vec3 N = normalize(v_Normal);
    vec3 L = normalize(u_LightPos - v_Position);
    vec3 radiance = u_Color / PI * u_LightColor * max(dot(N, L), 0.0);
    // monitor is not linear -> gamma correct
    radiance = pow(radiance, vec3(1.0 / 2.2));
    fragColor = vec4(radiance, 1.0);
}
