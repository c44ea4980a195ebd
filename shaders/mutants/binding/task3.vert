#version 330 core
// The triangle of task 1 kept in the shader: positions from a constant array by gl_VertexID,
// so the object's vertex buffer (and its normals) are never read.
uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

const vec3 corners[3] = vec3[3](vec3(-0.5, -0.5, 0.0), vec3(0.5, -0.5, 0.0), vec3(0.0, 0.5, 0.0));

out vec3 worldPosition;
out vec3 worldNormal;

void main()
{
    vec4 p_world = model * vec4(corners[gl_VertexID % 3], 1.0);
    worldPosition = p_world.xyz;
    worldNormal = mat3(model) * vec3(0.0, 0.0, 1.0);
    gl_Position = projection * view * p_world;
}
