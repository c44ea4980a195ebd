#version 330 core
out vec4 FragColor;

in VS_OUT {
    vec3 FragPos;
    vec3 Normal;
} fs_in;

uniform vec3 lightPos;
uniform vec3 objectColor;
uniform vec3 lightColor;

void main()
{
    vec3 ambient = 0.15 * lightColor * objectColor;

    vec3 norm = normalize(fs_in.Normal);
    vec3 lightDir = normalize(lightPos - fs_in.FragPos);
    vec3 diffuse = max(dot(norm, lightDir), 0.0) * lightColor * objectColor / 3.14159265;

    FragColor = vec4(ambient + diffuse, 1.0);
}
