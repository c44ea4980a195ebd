#version 330 core

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

uniform mat4 u_To_camera_space;  // camera, model transform
uniform mat4 u_projection;

out vec3 v_position;  // camera space
out vec3 v_normal;    // camera space

void main()
{
    vec4 p = u_To_camera_space * vec4(a_position, 1.0);
    v_position = p.xyz;
    v_normal = mat3(transpose(inverse(u_To_camera_space))) * a_normal;
    gl_Position = u_projection * p;
}
