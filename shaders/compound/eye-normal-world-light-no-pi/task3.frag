#version 430 core
in vec3 worldPos;
in vec3 eyeNormal;

uniform vec3 uLightPos;   // world space
uniform vec3 uKd;
uniform vec3 uLightColor;

out vec4 fragColor;

void main() {
    vec3 n = normalize(eyeNormal);
    vec3 l = normalize(uLightPos - worldPos);
    fragColor = vec4(uKd * uLightColor * max(dot(n, l), 0.0), 1.0);
}
