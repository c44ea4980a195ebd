#version 330 core
in vec3 FragPos;
in vec3 Normal;
in vec3 VertColor;   // not used any more: the object has one colour now

uniform vec3 lightPos;
uniform vec3 objectColor;
uniform vec3 lightColor;

out vec4 FragColor;

void main()
{
    vec3 n = normalize(Normal);
    vec3 l = normalize(lightPos - FragPos);
    vec3 diffuse = objectColor / 3.14159265 * lightColor * max(dot(n, l), 0.0);
    FragColor = vec4(diffuse, 1.0);
}
