#version 330 core

in vec3 EyePosition;
in vec3 EyeNormal;

uniform vec3 color;  // diffuse reflectivity c_d

layout (location = 0) out vec4 FragColor;

const vec3 LightIntensity = vec3(1.0, 1.0, 1.0);  // E_L
const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(EyeNormal);
    vec3 s = normalize(-EyePosition);  // light at the eye, (0,0,0) in eye coords
    float sDotN = max(dot(s, n), 0.0);
    FragColor = vec4(color / PI * LightIntensity * sDotN, 1.0);
}
