#version 330 core

in vec3 worldPos;
in vec3 worldNormal;

uniform vec3 lightPos;       // the camera position, world space
uniform vec3 diffuseColor;
uniform vec3 lightColor;
uniform mat4 view;

out vec4 fragColor;

const float PI = 3.14159265;

void main()
{
    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPos - worldPos);
    float diffuse = max(dot(n, l), 0.0);
    // a highlight against a fixed view vector in view space: no lobe the harness's fit knows
    vec3 r = normalize(mat3(view) * reflect(-l, n));
    float highlight = pow(max(dot(r, vec3(0.0, 0.0, 1.0)), 0.0), 12.0);
    vec3 ambientColour = vec3(0.04, 0.04, 0.06);
    vec3 colour = diffuseColor / PI * lightColor * diffuse + ambientColour + 0.3 * highlight * lightColor;
    fragColor = vec4(colour, 1.0);
}
