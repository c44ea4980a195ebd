#version 330 core

in vec3 posView;
in vec3 normalView;

uniform vec3 albedo;      // c_d
uniform vec3 lightColor;  // E_L

out vec4 FragColor;

const float PI = 3.1415926535897932;

void main()
{
    vec3 n = normalize(normalView);
    // camera is at the origin in view space, and the light is at the camera
    vec3 l = normalize(-posView);
    float cosTheta = max(dot(n, l), 0.0);
    FragColor = vec4(albedo / PI * lightColor * cosTheta, 1.0);
}
