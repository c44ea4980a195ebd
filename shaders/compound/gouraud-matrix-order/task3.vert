#version 330 core

in vec3 vPosition;
in vec3 vNormal;

uniform mat4 uModel;
uniform mat4 uView;
uniform mat4 uProjection;
uniform vec3 uLightPosition;   // world space (the camera)
uniform vec3 uDiffuse;
uniform vec3 uLightColor;

out vec3 fColor;

const float PI = 3.14159265358979;

void main()
{
    vec3 P = vec3(uModel * vec4(vPosition, 1.0));
    vec3 N = normalize(mat3(transpose(inverse(uModel))) * vNormal);
    vec3 L = normalize(uLightPosition - P);
    fColor = uDiffuse / PI * uLightColor * max(dot(N, L), 0.0);   // lambert, per vertex

    gl_Position = uProjection * uModel * uView * vec4(vPosition, 1.0);
}
