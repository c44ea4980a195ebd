


#include <cmath>
#include <iostream>
#include <stdexcept>
#include <vector>

#include "Renderer.h"


static const char* vertex_shader_source = R"""(
#version 330 core

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;

uniform mat4 model_matrix;
uniform mat4 view_matrix;
uniform mat4 projection_matrix;

out vec3 f_position;   // world space
out vec3 f_normal;     // world space

void main()
{
	vec4 world = model_matrix * vec4(v_position, 1.0f);
	f_position = world.xyz;
	f_normal = mat3(transpose(inverse(model_matrix))) * v_normal;
	gl_Position = projection_matrix * view_matrix * world;
}
)""";

static const char* fragment_shader_source = R"glsl(
#version 330 core

in vec3 f_position;
in vec3 f_normal;

uniform vec3 eye_position;   // the point light sits at the camera
uniform vec3 albedo;

out vec4 fragment_color;

void main()
{
	const float PI = 3.14159265f;
	const vec3 E_L = vec3(2.5f);
	vec3 n = normalize(f_normal);
	vec3 l = normalize(eye_position - f_position);
	fragment_color = vec4(albedo / PI * E_L * max(dot(n, l), 0.0f), 1.0f);
}
)glsl";


static GLuint createShader(GLenum type, const char* source)
{
	GLuint shader = glCreateShader(type);
	glShaderSource(shader, 1, &source, nullptr);
	glCompileShader(shader);

	GLint status;
	glGetShaderiv(shader, GL_COMPILE_STATUS, &status);
	if (!status)
	{
		char log[4096];
		glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
		throw std::runtime_error(log);
	}
	return shader;
}

static math::float4x4 translate(float x, float y, float z)
{
	return math::float4x4(1.0f, 0.0f, 0.0f, x,
	                      0.0f, 1.0f, 0.0f, y,
	                      0.0f, 0.0f, 1.0f, z,
	                      0.0f, 0.0f, 0.0f, 1.0f);
}

static math::float4x4 rotateY(float phi)
{
	float c = std::cos(phi), s = std::sin(phi);
	return math::float4x4(c, 0.0f, s, 0.0f,
	                      0.0f, 1.0f, 0.0f, 0.0f,
	                      -s, 0.0f, c, 0.0f,
	                      0.0f, 0.0f, 0.0f, 1.0f);
}

static math::float4x4 rotateZ(float phi)
{
	float c = std::cos(phi), s = std::sin(phi);
	return math::float4x4(c, -s, 0.0f, 0.0f,
	                      s, c, 0.0f, 0.0f,
	                      0.0f, 0.0f, 1.0f, 0.0f,
	                      0.0f, 0.0f, 0.0f, 1.0f);
}


Renderer::Renderer(GL::platform::Window& window)
	: BasicRenderer(window, 3, 3), viewport_width(800), viewport_height(600)
{
	glClearColor(0.05f, 0.05f, 0.1f, 1.0f);
	glEnable(GL_DEPTH_TEST);
	glDepthFunc(GL_LESS);

	// an octahedron: the corners +-x, +-y, +-z; one flat triangle per octant, wound counter-clockwise from outside
	std::vector<math::float3> positions;
	std::vector<math::float3> normals;
	for (int octant = 0; octant < 8; ++octant)
	{
		float sx = (octant & 1) ? -1.0f : 1.0f;
		float sy = (octant & 2) ? -1.0f : 1.0f;
		float sz = (octant & 4) ? -1.0f : 1.0f;
		math::float3 a(sx, 0.0f, 0.0f), b(0.0f, sy, 0.0f), c(0.0f, 0.0f, sz);
		if (sx * sy * sz < 0.0f)
			std::swap(b, c);
		math::float3 n = normalize(math::float3(sx, sy, sz));
		positions.push_back(a); positions.push_back(b); positions.push_back(c);
		normals.push_back(n); normals.push_back(n); normals.push_back(n);
	}
	vertex_count = static_cast<GLsizei>(positions.size());

	glGenVertexArrays(1, &vao);
	glBindVertexArray(vao);
	glGenBuffers(2, buffers);

	glBindBuffer(GL_ARRAY_BUFFER, buffers[0]);
	glBufferData(GL_ARRAY_BUFFER, positions.size() * sizeof(math::float3), &positions[0], GL_STATIC_DRAW);
	glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
	glEnableVertexAttribArray(0);

	glBindBuffer(GL_ARRAY_BUFFER, buffers[1]);
	glBufferData(GL_ARRAY_BUFFER, normals.size() * sizeof(math::float3), &normals[0], GL_STATIC_DRAW);
	glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
	glEnableVertexAttribArray(1);

	glBindVertexArray(0);

	GLuint vs = createShader(GL_VERTEX_SHADER, vertex_shader_source);
	GLuint fs = createShader(GL_FRAGMENT_SHADER, fragment_shader_source);
	program = glCreateProgram();
	glAttachShader(program, vs);
	glAttachShader(program, fs);
	glLinkProgram(program);
	glDeleteShader(vs);
	glDeleteShader(fs);

	uniform_model = glGetUniformLocation(program, "model_matrix");
	uniform_view = glGetUniformLocation(program, "view_matrix");
	uniform_projection = glGetUniformLocation(program, "projection_matrix");
	uniform_eye = glGetUniformLocation(program, "eye_position");
	uniform_albedo = glGetUniformLocation(program, "albedo");

	// camera (eqs. 5 and 6)
	eye = math::float3(0.0f, 2.0f, 6.0f);
	math::float3 lookat(0.0f, 0.0f, 0.0f);
	math::float3 v_up(0.0f, 1.0f, 0.0f);
	math::float3 w = normalize(eye - lookat);
	math::float3 u = normalize(cross(v_up, w));
	math::float3 v = cross(w, u);
	V = math::float4x4(u.x, u.y, u.z, -dot(eye, u),
	                   v.x, v.y, v.z, -dot(eye, v),
	                   w.x, w.y, w.z, -dot(eye, w),
	                   0.0f, 0.0f, 0.0f, 1.0f);

	window.attach(this);
}

Renderer::~Renderer()
{
	glDeleteProgram(program);
	glDeleteBuffers(2, buffers);
	glDeleteVertexArrays(1, &vao);
}

void Renderer::resize(int width, int height)
{
	viewport_width = width;
	viewport_height = height;

	// perspective projection (eq. 4): vertical field of view beta, aspect a = w / h (eq. 3)
	float beta = 50.0f * math::constants<float>::pi() / 180.0f;
	float a = static_cast<float>(width) / static_cast<float>(height);
	float n = 0.5f, f = 30.0f;
	float t = std::tan(beta * 0.5f);
	P = math::float4x4(1.0f / (a * t), 0.0f, 0.0f, 0.0f,
	                   0.0f, 1.0f / t, 0.0f, 0.0f,
	                   0.0f, 0.0f, -(f + n) / (f - n), -(2.0f * f * n) / (f - n),
	                   0.0f, 0.0f, -1.0f, 0.0f);
}

void Renderer::render()
{
	glViewport(0, 0, viewport_width, viewport_height);
	glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

	glUseProgram(program);

	// our matrices are row-major, OpenGL reads column-major: hand over the transposes
	math::float4x4 Vt = transpose(V);
	math::float4x4 Pt = transpose(P);
	glUniformMatrix4fv(uniform_view, 1, GL_FALSE, &Vt._11);
	glUniformMatrix4fv(uniform_projection, 1, GL_FALSE, &Pt._11);
	glUniform3f(uniform_eye, eye.x, eye.y, eye.z);

	// the model matrix, demonstrated by three instances in different places and orientations
	const math::float3 albedo[3] = { math::float3(0.9f, 0.2f, 0.2f), math::float3(0.2f, 0.9f, 0.2f), math::float3(0.2f, 0.3f, 0.9f) };
	glBindVertexArray(vao);
	for (int i = 0; i < 3; ++i)
	{
		math::float4x4 M = translate(2.5f * (i - 1), 0.0f, 0.0f) * rotateY(0.6f * i) * rotateZ(0.3f * (1 - i));
		math::float4x4 Mt = transpose(M);
		glUniformMatrix4fv(uniform_model, 1, GL_FALSE, &Mt._11);
		glUniform3f(uniform_albedo, albedo[i].x, albedo[i].y, albedo[i].z);
		glDrawArrays(GL_TRIANGLES, 0, vertex_count);
	}
	glBindVertexArray(0);

	swapBuffers();
}
