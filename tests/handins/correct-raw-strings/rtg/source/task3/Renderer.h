


#ifndef INCLUDED_RENDERER
#define INCLUDED_RENDERER

#pragma once

#include <GL/gl.h>

#include <framework/BasicRenderer.h>
#include <math/vector.h>
#include <math/matrix.h>


class Renderer : public BasicRenderer
{
private:
	int viewport_width;
	int viewport_height;

	GLuint vao;
	GLuint buffers[2];   // positions, normals
	GLsizei vertex_count;

	GLuint program;
	GLint uniform_model;
	GLint uniform_view;
	GLint uniform_projection;
	GLint uniform_eye;
	GLint uniform_albedo;

	math::float3 eye;
	math::float4x4 V;
	math::float4x4 P;

public:
	Renderer(const Renderer&) = delete;
	Renderer& operator =(const Renderer&) = delete;

	Renderer(GL::platform::Window& window);
	~Renderer();

	void resize(int width, int height);
	void render();
};

#endif  // INCLUDED_RENDERER
