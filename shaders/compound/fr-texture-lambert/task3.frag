#version 330 core

in vec3 worldPos;
in vec3 worldNormal;
in vec2 uv;

uniform sampler2D faceTex;   // c_d per texel
uniform vec4 LightRGB;       // E_L
uniform vec3 lightPos;       // at the camera

out vec4 outColor;

const float PI = 3.14159265;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPos - worldPos);
    outColor = texture(faceTex, uv) / PI * LightRGB * max(dot(n, l), 0.0);
}
