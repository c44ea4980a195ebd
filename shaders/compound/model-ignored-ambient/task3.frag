#version 430 core

in vec3 pass_position;
in vec3 pass_normal;

uniform vec3 lightPosition;
uniform vec3 materialColor;
uniform vec3 lightColor;

out vec4 out_Color;

void main()
{
    const float pi = 3.14159265358979;
    vec3 n = normalize(pass_normal);
    vec3 l = normalize(lightPosition - pass_position);
    vec3 ambient = 0.2 * materialColor;   // so the back faces are not pitch black
    vec3 diffuse = materialColor / pi * lightColor * max(dot(n, l), 0.0);
    out_Color = vec4(ambient + diffuse, 1.0);
}
