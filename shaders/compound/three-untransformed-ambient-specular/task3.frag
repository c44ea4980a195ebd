#version 450 core
layout(location = 0) in vec3 frag_position;
layout(location = 1) in vec3 frag_normal;

layout(location = 3) uniform vec3 camera_position;   // the light is here
layout(location = 4) uniform vec3 color;
layout(location = 5) uniform vec3 light_color;

layout(location = 0) out vec4 out_color;

const float pi = 3.14159265358979;

void main()
{
    vec3 n = normalize(frag_normal);
    vec3 l = normalize(camera_position - frag_position);
    vec3 v = l;   // camera and light coincide
    vec3 r = reflect(-l, n);

    vec3 ambient  = 0.1 * color * light_color;
    vec3 diffuse  = color / pi * light_color * max(dot(n, l), 0.0);
    vec3 specular = 0.4 * light_color * pow(max(dot(r, v), 0.0), 20.0);
    out_color = vec4(ambient + diffuse + specular, 1.0);
}
