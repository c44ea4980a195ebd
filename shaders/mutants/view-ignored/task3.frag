#version 410 core

in vec3 v_worldPos;
in vec3 v_worldNormal;

uniform vec3 LightPosition;  // world space, at the camera
uniform vec3 u_color;
uniform vec3 lightColor;

out vec4 o_color;

const float PI = 3.14159265358979;

void main()
{
    vec3 N = normalize(v_worldNormal);
    vec3 L = normalize(LightPosition - v_worldPos);
    float NdotL = max(dot(N, L), 0.0);
    o_color = vec4(u_color / PI * lightColor * NdotL, 1.0);
}
