#version 330 core

in vec3 weltPosition;
in vec3 weltNormale;

uniform vec3 lichtPosition;  // Lichtquelle an der Kameraposition (Weltkoordinaten)
uniform vec3 diffusFarbe;    // c_d
uniform vec3 lichtFarbe;     // E_L

out vec4 farbe;

const float PI = 3.14159265358979;

void main()
{
    vec3 n = normalize(weltNormale);
    vec3 l = normalize(lichtPosition - weltPosition);
    farbe = vec4(diffusFarbe / PI * lichtFarbe * max(dot(n, l), 0.0), 1.0);
}
