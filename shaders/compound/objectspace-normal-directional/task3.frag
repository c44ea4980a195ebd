#version 330 core

in vec3 Position_worldspace;
in vec3 Normal_worldspace;

out vec3 color;

uniform vec3 CameraPosition_worldspace;
uniform vec3 MaterialDiffuseColor;
uniform vec3 LightColor;

void main(){
    float pi = 3.14159265;

    vec3 n = normalize(Normal_worldspace);
    // Direction of the light (the light is at the camera)
    vec3 l = normalize(CameraPosition_worldspace);
    float cosTheta = clamp(dot(n, l), 0, 1);

    color = MaterialDiffuseColor / pi * LightColor * cosTheta;
}
