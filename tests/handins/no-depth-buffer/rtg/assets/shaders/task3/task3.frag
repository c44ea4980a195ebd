#version 330 core

// task 3: lambertian shading, eq. (7), with a point light at the camera position

in vec3 world_position;
in vec3 world_normal;

uniform vec3 lightPosition;
uniform vec3 diffuseColor;
uniform vec3 lightColor;

out vec4 color;

const float pi = 3.14159265;

void main()
{
	vec3 n = normalize(world_normal);
	vec3 l = normalize(lightPosition - world_position);
	vec3 radiance = diffuseColor / pi * lightColor * max(dot(n, l), 0.0);
	color = vec4(radiance, 1.0);
}
