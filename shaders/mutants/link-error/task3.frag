#version 330 core

in vec3 FragPos;
in vec3 vNormal;

uniform vec3 albedo;
uniform vec3 lightColor;

out vec4 FragColor;

const float PI = 3.1415926535897932;

void main()
{
    vec3 n = normalize(vNormal);
    vec3 l = normalize(-FragPos);   // camera at the origin
    FragColor = vec4(albedo / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
