#version 330 core
in vec3 p;
layout(location = 0) out vec4 color;
void main()
{
	color = vec4(0.5 + 0.5 * p, 1.0);
}
