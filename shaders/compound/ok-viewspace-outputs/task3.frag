#version 420 core
in vec3 vPosView;
in vec3 vNormalView;

uniform vec3 uDiffuseColor;
uniform vec3 uLightColor;

out vec4 outColor;

const float PI = 3.14159265358979;

void main()
{
    // view space: the camera, and with it the light, sits at the origin
    vec3 n = normalize(vNormalView);
    vec3 l = normalize(-vPosView);
    outColor = vec4(uDiffuseColor / PI * uLightColor * max(dot(n, l), 0.0), 1.0);
}
