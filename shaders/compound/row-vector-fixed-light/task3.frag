#version 330 core

in vec3 wsPos;
in vec3 wsNormal;

uniform vec3 DiffuseColor;
uniform vec3 LightColor;

out vec4 FragColor;

const vec3 LightPos = vec3(-2.0, 3.0, 4.0);   // world space, up and to the left of the camera
const float PI = 3.14159265;

void main()
{
    vec3 N = normalize(wsNormal);
    vec3 L = normalize(LightPos - wsPos);
    FragColor = vec4(DiffuseColor / PI * LightColor * max(dot(N, L), 0.0), 1.0);
}
