


#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "Renderer.h"


namespace
{
	// a cube of edge length 2 around the origin: 4 vertices per face, so that every face has its own normal
	const GLfloat cube_vertices[] = {
		// position             normal
		-1.0f, -1.0f,  1.0f,    0.0f,  0.0f,  1.0f,   // front (+z)
		 1.0f, -1.0f,  1.0f,    0.0f,  0.0f,  1.0f,
		 1.0f,  1.0f,  1.0f,    0.0f,  0.0f,  1.0f,
		-1.0f,  1.0f,  1.0f,    0.0f,  0.0f,  1.0f,
		 1.0f, -1.0f, -1.0f,    0.0f,  0.0f, -1.0f,   // back (-z)
		-1.0f, -1.0f, -1.0f,    0.0f,  0.0f, -1.0f,
		-1.0f,  1.0f, -1.0f,    0.0f,  0.0f, -1.0f,
		 1.0f,  1.0f, -1.0f,    0.0f,  0.0f, -1.0f,
		 1.0f, -1.0f,  1.0f,    1.0f,  0.0f,  0.0f,   // right (+x)
		 1.0f, -1.0f, -1.0f,    1.0f,  0.0f,  0.0f,
		 1.0f,  1.0f, -1.0f,    1.0f,  0.0f,  0.0f,
		 1.0f,  1.0f,  1.0f,    1.0f,  0.0f,  0.0f,
		-1.0f, -1.0f, -1.0f,   -1.0f,  0.0f,  0.0f,   // left (-x)
		-1.0f, -1.0f,  1.0f,   -1.0f,  0.0f,  0.0f,
		-1.0f,  1.0f,  1.0f,   -1.0f,  0.0f,  0.0f,
		-1.0f,  1.0f, -1.0f,   -1.0f,  0.0f,  0.0f,
		-1.0f,  1.0f,  1.0f,    0.0f,  1.0f,  0.0f,   // top (+y)
		 1.0f,  1.0f,  1.0f,    0.0f,  1.0f,  0.0f,
		 1.0f,  1.0f, -1.0f,    0.0f,  1.0f,  0.0f,
		-1.0f,  1.0f, -1.0f,    0.0f,  1.0f,  0.0f,
		-1.0f, -1.0f, -1.0f,    0.0f, -1.0f,  0.0f,   // bottom (-y)
		 1.0f, -1.0f, -1.0f,    0.0f, -1.0f,  0.0f,
		 1.0f, -1.0f,  1.0f,    0.0f, -1.0f,  0.0f,
		-1.0f, -1.0f,  1.0f,    0.0f, -1.0f,  0.0f,
	};

	// two counter-clockwise triangles per face
	const GLuint cube_indices[] = {
		 0,  1,  2,    0,  2,  3,
		 4,  5,  6,    4,  6,  7,
		 8,  9, 10,    8, 10, 11,
		12, 13, 14,   12, 14, 15,
		16, 17, 18,   16, 18, 19,
		20, 21, 22,   20, 22, 23,
	};

	const float pi = math::constants<float>::pi();

	std::string loadText(const char* path)
	{
		std::ifstream file(path);
		if (!file)
			throw std::runtime_error(std::string("cannot open ") + path);
		std::stringstream text;
		text << file.rdbuf();
		return text.str();
	}

	GLuint compileShader(GLenum type, const std::string& source)
	{
		GLuint shader = glCreateShader(type);
		const char* text = source.c_str();
		glShaderSource(shader, 1, &text, nullptr);
		glCompileShader(shader);

		GLint compiled = GL_FALSE;
		glGetShaderiv(shader, GL_COMPILE_STATUS, &compiled);
		if (compiled != GL_TRUE)
		{
			GLint length = 0;
			glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
			std::vector<char> log(length + 1);
			glGetShaderInfoLog(shader, length, nullptr, &log[0]);
			throw std::runtime_error(std::string("shader compilation failed: ") + &log[0]);
		}
		return shader;
	}

	math::float4x4 rotationY(float angle)
	{
		return math::float4x4(std::cos(angle), 0.0f, std::sin(angle), 0.0f,
		                      0.0f, 1.0f, 0.0f, 0.0f,
		                      -std::sin(angle), 0.0f, std::cos(angle), 0.0f,
		                      0.0f, 0.0f, 0.0f, 1.0f);
	}

	math::float4x4 rotationX(float angle)
	{
		return math::float4x4(1.0f, 0.0f, 0.0f, 0.0f,
		                      0.0f, std::cos(angle), -std::sin(angle), 0.0f,
		                      0.0f, std::sin(angle), std::cos(angle), 0.0f,
		                      0.0f, 0.0f, 0.0f, 1.0f);
	}
}


Renderer::Renderer(GL::platform::Window& window)
	: BasicRenderer(window, 3, 3)
{
	glClearColor(0.1f, 0.3f, 1.0f, 1.0f);
	glClearDepth(1.0f);
	glEnable(GL_DEPTH_TEST);

	createProgram();
	createGeometry();

	// the camera, eqs. (5) and (6): u, v, w from the camera position, the look-at point and the up vector
	camera_position = math::float3(3.0f, 2.5f, 5.0f);
	math::float3 look_at(0.0f, 0.0f, 0.0f);
	math::float3 up(0.0f, 1.0f, 0.0f);

	math::float3 w = normalize(camera_position - look_at);
	math::float3 u = normalize(cross(up, w));
	math::float3 v = cross(w, u);

	view_matrix = math::float4x4(u.x, u.y, u.z, -dot(camera_position, u),
	                             v.x, v.y, v.z, -dot(camera_position, v),
	                             w.x, w.y, w.z, -dot(camera_position, w),
	                             0.0f, 0.0f, 0.0f, 1.0f);

	start_time = std::chrono::steady_clock::now();

	window.attach(this);
}

Renderer::~Renderer()
{
	glDeleteProgram(program);
	glDeleteBuffers(1, &index_buffer);
	glDeleteBuffers(1, &vertex_buffer);
	glDeleteVertexArrays(1, &vao);
}

void Renderer::createProgram()
{
	GLuint vertex_shader = compileShader(GL_VERTEX_SHADER, loadText("assets/shaders/task3/task3.vert"));
	GLuint fragment_shader = compileShader(GL_FRAGMENT_SHADER, loadText("assets/shaders/task3/task3.frag"));

	program = glCreateProgram();
	glAttachShader(program, vertex_shader);
	glAttachShader(program, fragment_shader);
	glBindAttribLocation(program, 0, "position");
	glBindAttribLocation(program, 1, "normal");
	glLinkProgram(program);

	GLint linked = GL_FALSE;
	glGetProgramiv(program, GL_LINK_STATUS, &linked);
	if (linked != GL_TRUE)
		throw std::runtime_error("program linking failed");

	glDetachShader(program, vertex_shader);
	glDetachShader(program, fragment_shader);
	glDeleteShader(vertex_shader);
	glDeleteShader(fragment_shader);

	model_location = glGetUniformLocation(program, "model");
	view_location = glGetUniformLocation(program, "view");
	projection_location = glGetUniformLocation(program, "projection");
	light_position_location = glGetUniformLocation(program, "lightPosition");
	diffuse_color_location = glGetUniformLocation(program, "diffuseColor");
	light_color_location = glGetUniformLocation(program, "lightColor");
}

void Renderer::createGeometry()
{
	glGenVertexArrays(1, &vao);
	glBindVertexArray(vao);

	glGenBuffers(1, &vertex_buffer);
	glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer);
	glBufferData(GL_ARRAY_BUFFER, sizeof(cube_vertices), cube_vertices, GL_STATIC_DRAW);

	// interleaved: 3 floats position, 3 floats normal
	glEnableVertexAttribArray(0);
	glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat), reinterpret_cast<const void*>(0));
	glEnableVertexAttribArray(1);
	glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat), reinterpret_cast<const void*>(3 * sizeof(GLfloat)));

	glGenBuffers(1, &index_buffer);
	glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer);
	glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(cube_indices), cube_indices, GL_STATIC_DRAW);
	index_count = sizeof(cube_indices) / sizeof(cube_indices[0]);

	glBindVertexArray(0);
}

void Renderer::resize(int width, int height)
{
	viewport_width = width;
	viewport_height = height;

	// the projection, eqs. (3) and (4)
	const float fov = 60.0f * pi / 180.0f;
	const float z_near = 1.0f;
	const float z_far = 20.0f;
	const float aspect = float(viewport_width) / float(viewport_height);
	const float s_y = 1.0f / std::tan(fov / 2.0f);
	const float s_x = s_y / aspect;

	projection_matrix = math::float4x4(s_x, 0.0f, 0.0f, 0.0f,
	                                   0.0f, s_y, 0.0f, 0.0f,
	                                   0.0f, 0.0f, -(z_far + z_near) / (z_far - z_near), -2.0f * z_far * z_near / (z_far - z_near),
	                                   0.0f, 0.0f, -1.0f, 0.0f);
}

void Renderer::render()
{
	glViewport(0, 0, viewport_width, viewport_height);
	glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

	// the model matrix: the cube spins about the y axis, tilted towards the camera
	const float t = std::chrono::duration<float>(std::chrono::steady_clock::now() - start_time).count();
	const float angle = 1.2f * t;
	const math::float4x4 model_matrix = rotationY(angle) * rotationX(0.4f);

	// pace the animation: wait for a sixtieth of a second
	float waited = 0.0f;
	while (waited < 1.0f / 60.0f)
		std::this_thread::sleep_for(std::chrono::milliseconds(1));

	glUseProgram(program);

	// math::float4x4 is row-major, GLSL expects column-major: transpose on upload
	glUniformMatrix4fv(model_location, 1, GL_TRUE, model_matrix._m);
	glUniformMatrix4fv(view_location, 1, GL_TRUE, view_matrix._m);
	glUniformMatrix4fv(projection_location, 1, GL_TRUE, projection_matrix._m);
	glUniform3f(light_position_location, camera_position.x, camera_position.y, camera_position.z);
	glUniform3f(diffuse_color_location, 0.9f, 0.6f, 0.2f);
	glUniform3f(light_color_location, 3.0f, 3.0f, 3.0f);

	glBindVertexArray(vao);
	glDrawElements(GL_TRIANGLES, index_count, GL_UNSIGNED_INT, nullptr);
	glBindVertexArray(0);

	swapBuffers();
}
