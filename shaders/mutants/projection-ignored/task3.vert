#version 330 core

in vec3 vPosition;
in vec3 vNormal;

uniform mat4 modelView;
uniform mat4 projection;

out vec3 fPos;
out vec3 fNormal;

// TODO projection matrix is broken, use a simple ortho for now
const mat4 ortho = mat4(0.5, 0.0,  0.0, 0.0,
                        0.0, 0.5,  0.0, 0.0,
                        0.0, 0.0, -0.1, 0.0,
                        0.0, 0.0,  0.0, 1.0);

void main()
{
    vec4 pos = modelView * vec4(vPosition, 1.0);
    fPos = pos.xyz;
    fNormal = transpose(inverse(mat3(modelView))) * vNormal;
    gl_Position = ortho * pos;
}
