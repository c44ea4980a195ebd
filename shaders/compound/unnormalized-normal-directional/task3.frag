#version 330 core

in vec3 Position;
in vec3 Normal;

uniform vec3 Kd;              // diffuse reflectivity
uniform vec3 LightIntensity;  // E_L

out vec4 FragColor;

void main()
{
    vec3 n = Normal;                  // already unit length from the normal matrix
    vec3 s = vec3(0.0, 0.0, 1.0);     // direction to the light (the eye), eye coordinates
    float sDotN = max(dot(s, n), 0.0);
    vec3 diffuse = Kd / 3.14159265 * LightIntensity * sDotN;
    FragColor = vec4(diffuse, 1.0);
}
