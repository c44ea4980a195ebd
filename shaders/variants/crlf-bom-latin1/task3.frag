

#version 330 core

in vec3 worldPos;
in vec3 worldNormal;

uniform vec3 lightPos;     // Lichtquelle an der Kameraposition
uniform vec3 objectColor;  // c_d
uniform vec3 lightColor;   // E_L

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPos - worldPos);
    // Lambert, Gleichung (7): L = c_d/pi * E_L * max(n·l, 0) -- schön
    fragColor = vec4(objectColor / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
