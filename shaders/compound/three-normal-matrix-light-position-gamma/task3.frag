#version 330 core

in vec3 ex_WorldPos;
in vec3 ex_Normal;

uniform vec3 baseColor;
uniform vec3 lightColor;

out vec4 out_Color;

// the camera is at (0, 0, 4) in main.cpp, the light sits there too
const vec3 lightPosition = vec3(0.0, 0.0, 4.0);

void main(void)
{
    vec3 N = normalize(ex_Normal);
    vec3 L = normalize(lightPosition - ex_WorldPos);
    vec3 c = baseColor / 3.14159265 * lightColor * max(dot(N, L), 0.0);
    out_Color = vec4(pow(c, vec3(0.4545)), 1.0);   // sRGB-ish
}
