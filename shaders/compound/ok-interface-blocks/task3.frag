#version 410 core
in VertexData {
    vec3 position;
    vec3 normal;
} fs_in;

uniform vec3 u_light_position;
uniform vec3 u_albedo;
uniform vec3 u_light_color;

layout(location = 0) out vec4 frag_color;

void main()
{
    const float PI = 3.14159265358979;
    vec3 n = normalize(fs_in.normal);
    vec3 l = normalize(u_light_position - fs_in.position);
    frag_color = vec4(u_albedo / PI * u_light_color * max(dot(n, l), 0.0), 1.0);
}
