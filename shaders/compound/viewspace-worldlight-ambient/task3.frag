#version 420 core

in vec3 EyePosition;
in vec3 EyeNormal;

uniform mat4 View;
uniform vec3 Kd;               // diffuse reflectivity
uniform vec3 LightIntensity;   // E_L

layout(location = 0) out vec4 FragColor;

const float PI = 3.14159265358979;

void main()
{
    // the light sits at the camera: camera position from the inverse view matrix
    vec3 lightPos = inverse(View)[3].xyz;
    vec3 n = normalize(EyeNormal);
    vec3 s = normalize(lightPos - EyePosition);

    vec3 ambient = 0.1 * Kd * LightIntensity;
    vec3 diffuse = Kd / PI * LightIntensity * max(dot(s, n), 0.0);
    FragColor = vec4(ambient + diffuse, 1.0);
}
