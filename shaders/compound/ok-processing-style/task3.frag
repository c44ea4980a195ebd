#version 330 core

uniform vec3 lightDiffuse;   // E_L

in vec4 vertColor;
in vec3 ecNormal;
in vec3 lightDir;

out vec4 fragColor;

const float PI = 3.14159265358979;

void main() {
  vec3 direction = normalize(lightDir);
  vec3 normal = normalize(ecNormal);
  float intensity = max(0.0, dot(direction, normal));
  fragColor = vec4(vertColor.rgb / PI * lightDiffuse * intensity, 1.0);
}
