#version 330 core

in vec3 vPosition;
in vec3 vNormal;

uniform mat4 modelView;
uniform mat4 projection;

out vec3 fPos;     // eye space
out vec3 fNormal;  // eye space

void main()
{
    vec4 pos = modelView * vec4(vPosition, 1.0);
    fPos = pos.xyz;
    fNormal = transpose(inverse(mat3(modelView))) * vNormal;
    gl_Position = projection * pos;
}
