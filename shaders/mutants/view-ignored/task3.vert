#version 410 core

in vec3 a_Position;
in vec4 aNormal;

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_projection;

out vec3 v_worldPos;
out vec3 v_worldNormal;

void main()
{
    vec4 worldPos = u_model * vec4(a_Position, 1.0);
    v_worldPos = worldPos.xyz;
    v_worldNormal = mat3(transpose(inverse(u_model))) * aNormal.xyz;
    gl_Position = u_projection * worldPos;
}
