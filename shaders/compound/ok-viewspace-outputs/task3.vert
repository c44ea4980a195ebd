#version 420 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;

uniform mat4 uModel;
uniform mat4 uView;
uniform mat4 uProjection;

out vec3 vPosView;      // view space
out vec3 vNormalView;   // view space

void main()
{
    mat4 modelView = uView * uModel;
    vec4 pv = modelView * vec4(aPosition, 1.0);
    vPosView = pv.xyz;
    vNormalView = mat3(transpose(inverse(modelView))) * aNormal;
    gl_Position = uProjection * pv;
}
