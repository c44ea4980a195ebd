


#ifndef INCLUDED_TASK3_RENDERER
#define INCLUDED_TASK3_RENDERER

#pragma once

#include <chrono>
#include <string>

#include <GL/gl.h>

#include <framework/BasicRenderer.h>
#include <framework/math/vector.h>
#include <framework/math/matrix.h>


class Renderer : public BasicRenderer
{
private:
	int viewport_width = 0;
	int viewport_height = 0;

	GLuint vao = 0;
	GLuint vertex_buffer = 0;
	GLuint index_buffer = 0;
	GLsizei index_count = 0;

	GLuint program = 0;
	GLint model_location = -1;
	GLint view_location = -1;
	GLint projection_location = -1;
	GLint light_position_location = -1;
	GLint diffuse_color_location = -1;
	GLint light_color_location = -1;

	math::float3 camera_position;
	math::float4x4 projection_matrix;
	math::float4x4 view_matrix;

	std::chrono::steady_clock::time_point start_time;

	void createGeometry();
	void createProgram();

public:
	Renderer(const Renderer&) = delete;
	Renderer& operator =(const Renderer&) = delete;

	Renderer(GL::platform::Window& window);
	~Renderer();

	void resize(int width, int height);
	void render();
};

#endif  // INCLUDED_TASK3_RENDERER
