#version 330 core
in vec3 fragPos;
in vec3 fragNormal;

uniform vec3 cameraPosition;  // the light sits at the camera

out vec4 finalColor;

void main() {
    const float PI = 3.1415926535;
    vec3 surfaceColor = vec3(0.9, 0.5, 0.3);
    vec3 lightIntensity = vec3(3.0);
    vec3 n = normalize(fragNormal);
    vec3 l = normalize(cameraPosition - fragPos);
    finalColor = vec4(surfaceColor / PI * lightIntensity * max(dot(n, l), 0.0), 1.0);
}
