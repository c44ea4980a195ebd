#version 330 core

// task 3: object space -> world space (model) -> view space (view) -> clip space (projection)

in vec3 position;
in vec3 normal;

uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;

out vec3 world_position;
out vec3 world_normal;

void main()
{
	vec4 p = model * vec4(position, 1.0);
	world_position = p.xyz;
	// normals transform with the inverse transpose of the model matrix
	world_normal = transpose(inverse(mat3(model))) * normal;
	gl_Position = projection * view * p;
}
