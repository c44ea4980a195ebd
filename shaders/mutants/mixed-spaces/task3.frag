#version 330 core

in vec3 posView;
in vec3 normalWorld;

uniform vec3 albedo;
uniform vec3 lightColor;

out vec4 FragColor;

const float PI = 3.1415926535897932;

void main()
{
    vec3 n = normalize(normalWorld);
    vec3 l = normalize(-posView);   // camera at the origin
    FragColor = vec4(albedo / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
