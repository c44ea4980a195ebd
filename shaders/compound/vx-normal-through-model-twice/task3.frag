#version 330 core

// Assignment 3, task 3: reference fragment shader.
// Lambertian shading, eq. (7), lit by a point light at the camera position (sec. 3.2).
// All vectors are in world space ("keep track of which coordinate system you are in").

in vec3 worldPosition;
in vec3 worldNormal;

uniform vec3 lightPosition;  // world-space light position = camera position p_camera
uniform vec3 diffuseColor;   // c_d, diffuse reflectance
uniform vec3 lightColor;     // E_L, irradiance from the light source

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    // n: interpolation shortens the normal, so normalize again
    vec3 n = normalize(worldNormal);
    // l: direction from the surface point to the light source, normalized
    vec3 l = normalize(lightPosition - worldPosition);

    // Lambertian BRDF f_r = c_d / pi
    vec3 f_r = diffuseColor / PI;
    // eq. (7): L_o = c_d / pi * E_L * max(n . l, 0), products per colour channel
    vec3 L_o = f_r * lightColor * max(dot(n, l), 0.0);

    fragColor = vec4(L_o, 1.0);
}
