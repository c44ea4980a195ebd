#version 330 core

in vec3 normalView;
in vec3 toLightView;

uniform vec3 albedo;      // c_d
uniform vec3 lightColor;  // E_L

out vec4 FragColor;

const float PI = 3.1415926535897932;

void main()
{
    vec3 n = normalize(normalView);
    vec3 l = normalize(toLightView);
    FragColor = vec4(albedo / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
