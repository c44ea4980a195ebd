#version 330 core

in vec4 pos;
in vec3 norm;

uniform vec3 light;          // the camera position, world space
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

const float PI = 3.14159265;

void main()
{
    vec4 n = vec4(normalize(norm), 0.0);
    float c = max(dot(n, normalize(vec4(light, 1.0) - pos)), 0.0);
    fragColor = vec4(diffuseColor / PI * lightColor * c, 1.0);
}
