#version 400 core

in vec3 Position;
in vec3 Normal;

uniform vec3 LightPosition;   // world space, at the camera
uniform vec3 MaterialColor;
uniform vec3 LightColor;

out vec4 FragColor;

const float PI = 3.14159265358979;
const float GAMMA = 2.2;

void main()
{
    vec3 n = normalize(Normal);
    vec3 s = normalize(LightPosition - Position);
    vec3 L = MaterialColor / PI * LightColor * max(dot(s, n), 0.0);
    FragColor = vec4(pow(L, vec3(1.0 / GAMMA)), 1.0);
}
