#version 120

// Legacy OpenGL tutorial style: the fixed-function matrices and attributes instead of uniforms.

varying vec3 worldPosition;
varying vec3 worldNormal;

void main()
{
    worldPosition = (gl_ModelViewMatrix * gl_Vertex).xyz;
    worldNormal = gl_NormalMatrix * gl_Normal;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
