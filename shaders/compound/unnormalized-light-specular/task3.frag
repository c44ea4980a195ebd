#version 330 core

in vec3 v_FragPos;
in vec3 v_Normal;

uniform vec3 u_LightPosition;
uniform vec3 u_CameraPosition;
uniform vec3 u_Albedo;
uniform vec3 u_LightColor;

out vec4 color;

const float PI = 3.14159265;

void main()
{
    vec3 normal = normalize(v_Normal);
    vec3 lightDir = u_LightPosition - v_FragPos;
    float diff = max(dot(normal, lightDir), 0.0);
    vec3 diffuse = u_Albedo / PI * u_LightColor * diff;

    vec3 viewDir = normalize(u_CameraPosition - v_FragPos);
    vec3 halfway = normalize(lightDir + viewDir);
    vec3 specular = u_LightColor * 0.3 * pow(max(dot(normal, halfway), 0.0), 32.0);

    color = vec4(diffuse + specular, 1.0);
}
