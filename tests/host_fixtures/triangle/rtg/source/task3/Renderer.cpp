#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "Renderer.h"

namespace
{
	std::string load(const char* path)
	{
		FILE* f = std::fopen(path, "rb");
		if (!f)
		{
			std::printf("cannot open %s\n", path);
			std::exit(-1);
		}
		std::string text;
		char buf[512];
		size_t n;
		while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
			text.append(buf, n);
		std::fclose(f);
		return text;
	}

	GLuint compile(GLenum type, const std::string& source)
	{
		GLuint shader = glCreateShader(type);
		const char* s = source.c_str();
		glShaderSource(shader, 1, &s, nullptr);
		glCompileShader(shader);
		return shader;
	}
}

Renderer::Renderer(GL::platform::Window& window)
	: BasicRenderer(window, 3, 3), viewport_width(1), viewport_height(1), start(std::chrono::steady_clock::now())
{
	// Windows paths, as Visual Studio's working folder sees them: the harness maps them.
	GLuint vs = compile(GL_VERTEX_SHADER, load(".\\shaders\\task3\\triangle.vert"));
	GLuint fs = compile(GL_FRAGMENT_SHADER, load(".\\shaders\\task3\\triangle.frag"));
	program = glCreateProgram();
	glAttachShader(program, vs);
	glAttachShader(program, fs);
	glLinkProgram(program);
	loc_model = glGetUniformLocation(program, "model");
	loc_view = glGetUniformLocation(program, "view");
	loc_projection = glGetUniformLocation(program, "projection");

	const float vertices[] = {-0.8f, -0.6f, 0.0f, 0.8f, -0.6f, 0.0f, 0.0f, 0.8f, 0.0f};
	const GLushort indices[] = {0, 1, 2};
	glGenVertexArrays(1, &vao);
	glBindVertexArray(vao);
	glGenBuffers(1, &vbo);
	glBindBuffer(GL_ARRAY_BUFFER, vbo);
	glBufferData(GL_ARRAY_BUFFER, sizeof(vertices), vertices, GL_STATIC_DRAW);
	glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
	glEnableVertexAttribArray(0);
	glGenBuffers(1, &ibo);
	glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
	glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(indices), indices, GL_STATIC_DRAW);

	// The program's own error check sees its own errors, and only those.
	glEnable(0xFFFF);
	GLenum first = glGetError();
	GLenum second = glGetError();
	std::printf("probe %x %x\n", first, second);
	std::fflush(stdout);
}

Renderer::~Renderer()
{
	glDeleteBuffers(1, &ibo);
	glDeleteBuffers(1, &vbo);
	glDeleteVertexArrays(1, &vao);
	glDeleteProgram(program);
}

void Renderer::resize(int width, int height)
{
	viewport_width = width;
	viewport_height = height;
}

void Renderer::render()
{
	float t = std::chrono::duration<float>(std::chrono::steady_clock::now() - start).count();
	float aspect = static_cast<float>(viewport_width) / viewport_height;
	float fov = 60.0f * 3.14159265f / 180.0f, n = 0.1f, f = 100.0f;
	float s = 1.0f / std::tan(fov / 2.0f);
	math::float4x4 P(s / aspect, 0.0f, 0.0f, 0.0f,
	                 0.0f, s, 0.0f, 0.0f,
	                 0.0f, 0.0f, -(f + n) / (f - n), -2.0f * f * n / (f - n),
	                 0.0f, 0.0f, -1.0f, 0.0f);
	math::float4x4 V(1.0f, 0.0f, 0.0f, 0.0f,
	                 0.0f, 1.0f, 0.0f, 0.0f,
	                 0.0f, 0.0f, 1.0f, -3.0f,
	                 0.0f, 0.0f, 0.0f, 1.0f);
	float a = 2.0f * t;
	math::float4x4 M(std::cos(a), 0.0f, std::sin(a), 0.0f,
	                 0.0f, 1.0f, 0.0f, 0.0f,
	                 -std::sin(a), 0.0f, std::cos(a), 0.0f,
	                 0.0f, 0.0f, 0.0f, 1.0f);

	glViewport(0, 0, viewport_width, viewport_height);
	glClearColor(0.1f, 0.2f, 0.3f, 1.0f);
	glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
	glEnable(GL_DEPTH_TEST);
	glUseProgram(program);
	glUniformMatrix4fv(loc_model, 1, GL_TRUE, &M._11);
	glUniformMatrix4fv(loc_view, 1, GL_TRUE, &V._11);
	glUniformMatrix4fv(loc_projection, 1, GL_TRUE, &P._11);
	glBindVertexArray(vao);
	glDrawElements(GL_TRIANGLES, 3, GL_UNSIGNED_SHORT, nullptr);
	swapBuffers();
}
