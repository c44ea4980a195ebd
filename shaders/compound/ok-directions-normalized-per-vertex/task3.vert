#version 330 core
in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
uniform vec3 lightPosition;   // world space, = camera position

out vec3 vNormal;
out vec3 vToLight;

void main()
{
    vec4 worldPos = model * vec4(position, 1.0);
    vNormal = normalize(transpose(inverse(mat3(model))) * normal);
    vToLight = normalize(lightPosition - worldPos.xyz);
    gl_Position = projection * view * worldPos;
}
