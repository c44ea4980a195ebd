#ifndef INCLUDED_TASK3_RENDERER
#define INCLUDED_TASK3_RENDERER

#pragma once

#include <chrono>
#include <GL\GL.h>
#include <framework/BasicRenderer.h>
#include <framework/math/matrix.h>

class Renderer : public BasicRenderer
{
	GLuint program, vao, vbo, ibo;
	GLint loc_model, loc_view, loc_projection;
	int viewport_width, viewport_height;
	std::chrono::steady_clock::time_point start;

public:
	Renderer(GL::platform::Window& window);
	~Renderer();

	void resize(int width, int height);
	void render();
};

#endif
