#version 330 core

in vec3 EyePosition;
in vec3 EyeNormal;

uniform vec3 color;

layout (location = 0) out vec4 FragColor;

const vec3 LightIntensity = vec3(1.0, 1.0, 1.0);
const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(EyeNormal);
    vec3 s = normalize(vec3(0.0, 0.0, 1.0));  // light shines from the camera
    float sDotN = max(dot(s, n), 0.0);
    FragColor = vec4(color / PI * LightIntensity * sDotN, 1.0);
}
