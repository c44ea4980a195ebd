#version 330 core
layout(location = 0) in vec3 v_position;
uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
out vec3 p;
void main()
{
	p = v_position;
	gl_Position = projection * view * model * vec4(v_position, 1.0);
}
