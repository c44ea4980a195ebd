#version 330 core
in vec3 v_worldPos;
in vec3 v_worldNormal;

uniform mat4 viewMatrix;
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 fragColor;

void main()
{
    vec3 eye = vec3(inverse(viewMatrix)[3]);  // the camera, where the light is
    vec3 n = normalize(v_worldNormal);
    vec3 l = normalize(eye - v_worldPos);
    fragColor = vec4(diffuseColor / 3.14159265 * lightColor * max(dot(n, l), 0.0), 1.0);
}
