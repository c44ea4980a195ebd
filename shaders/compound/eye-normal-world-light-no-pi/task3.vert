#version 430 core
layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;

uniform mat4 uM;
uniform mat4 uV;
uniform mat4 uP;

out vec3 worldPos;
out vec3 eyeNormal;

void main() {
    vec4 w = uM * vec4(inPosition, 1.0);
    worldPos = w.xyz;
    eyeNormal = transpose(inverse(mat3(uV * uM))) * inNormal;
    gl_Position = uP * uV * w;
}
