#version 410 core

in vec3 in_Vertex;
in vec3 in_Normal;

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_proj;

out vec3 v_worldPos;
out vec3 v_worldNormal;

void main()
{
    mat4 mvp = u_model * u_view * u_proj;   // model-view-projection
    vec4 world = u_model * vec4(in_Vertex, 1.0);
    v_worldPos = world.xyz;
    v_worldNormal = transpose(inverse(mat3(u_model))) * in_Normal;
    gl_Position = mvp * vec4(in_Vertex, 1.0);
}
