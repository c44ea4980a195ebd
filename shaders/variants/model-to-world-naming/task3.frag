#version 330 core

uniform vec3 light_position;

in VS_OUT {
    vec3 vertex;
    vec3 normal;
} fs_in;

out vec4 frag_color;

void main()
{
    vec3 diffuse = vec3(0.85, 0.3, 0.45);
    vec3 n = normalize(fs_in.normal);
    vec3 L = normalize(light_position - fs_in.vertex);
    frag_color = vec4(diffuse / 3.14159265 * max(dot(n, L), 0.0), 1.0);
}
