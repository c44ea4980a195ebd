// shader-harness recorder: the hooks the generated wrappers call, and the program's glGetError.
//
// Invisible to the program: its GL errors are taken after each of its calls and handed back to
// its own glGetError() one at a time (Mesa keeps the first error until it is read: so does this);
// errors of the recorder's own queries are dropped; every binding the recorder changes to read a
// buffer is restored; depth is read only from a window with depth bits (headless.cpp).
#include <GL/gl.h>
#include <EGL/egl.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "harness_rt.h"
#include "recorder_hooks.h"
#include "recorder_real.h"
#include "sha1.h"

namespace
{
	GLenum g_pending = GL_NO_ERROR;  // the program's error, as the driver would still hold it
	int g_own = 0;                   // >0 while the recorder queries
	int g_draw_index = 0, g_draw_frame = -1;
	std::map<GLuint, GLenum> g_shader_type;
	std::map<GLuint, std::string> g_shader_source;
	std::set<std::string> g_written;
	std::map<GLuint, std::pair<size_t, std::string> > g_buffer_sha;  // buffer -> (size, sha) last written

	// Buffers larger than this are not copied at a draw (a note says so): no hand-in of the task
	// comes near (a cube is 1 KiB); it bounds what a program that leaks buffers can make us write.
	const GLint64 MAX_BUFFER = 64LL << 20;

	void ensure_loaded()
	{
		static bool loaded = false;
		if (!loaded)
		{
			loaded = true;
			harness_rec_load_all();
		}
	}

	void drain_into_pending(const char* after)
	{
		ensure_loaded();
		for (int guard = 0; guard < 8; ++guard)
		{
			GLenum e = hr_glGetError ? hr_glGetError() : GL_NO_ERROR;
			if (e == GL_NO_ERROR)
				return;
			if (g_pending == GL_NO_ERROR)
				g_pending = e;
			harness_rt::emit("{\"ev\":\"gl_error\",\"frame\":" + std::to_string(harness_rt::frame()) + ",\"call\":" + harness_rt::quote(after) + ",\"error\":" + std::to_string(e) + "}");
		}
	}

	void drop_errors()
	{
		for (int guard = 0; guard < 8 && hr_glGetError && hr_glGetError() != GL_NO_ERROR; ++guard)
		{
		}
	}

	struct Own
	{
		Own() { harness_rec_own_begin(); }
		~Own() { harness_rec_own_end(); }
	};

	GLint geti(GLenum pname)
	{
		GLint v = 0;
		hr_glGetIntegerv(pname, &v);
		return v;
	}

	const char* b(bool v) { return v ? "true" : "false"; }

	const char* stage_name(GLenum type)
	{
		switch (type)
		{
			case GL_VERTEX_SHADER: return "vertex";
			case GL_FRAGMENT_SHADER: return "fragment";
			case GL_GEOMETRY_SHADER: return "geometry";
			case GL_TESS_CONTROL_SHADER: return "tess_control";
			case GL_TESS_EVALUATION_SHADER: return "tess_evaluation";
			case GL_COMPUTE_SHADER: return "compute";
			default: return "unknown";
		}
	}

	// floats a uniform of this type holds (glGetUniformfv writes that many)
	int components(GLenum type)
	{
		switch (type)
		{
			case GL_FLOAT_VEC2: case GL_INT_VEC2: case GL_UNSIGNED_INT_VEC2: case GL_BOOL_VEC2: case GL_DOUBLE_VEC2: return 2;
			case GL_FLOAT_VEC3: case GL_INT_VEC3: case GL_UNSIGNED_INT_VEC3: case GL_BOOL_VEC3: case GL_DOUBLE_VEC3: return 3;
			case GL_FLOAT_VEC4: case GL_INT_VEC4: case GL_UNSIGNED_INT_VEC4: case GL_BOOL_VEC4: case GL_DOUBLE_VEC4: case GL_FLOAT_MAT2: case GL_DOUBLE_MAT2: return 4;
			case GL_FLOAT_MAT3: case GL_DOUBLE_MAT3: return 9;
			case GL_FLOAT_MAT4: case GL_DOUBLE_MAT4: return 16;
			case GL_FLOAT_MAT2x3: case GL_FLOAT_MAT3x2: case GL_DOUBLE_MAT2x3: case GL_DOUBLE_MAT3x2: return 6;
			case GL_FLOAT_MAT2x4: case GL_FLOAT_MAT4x2: case GL_DOUBLE_MAT2x4: case GL_DOUBLE_MAT4x2: return 8;
			case GL_FLOAT_MAT3x4: case GL_FLOAT_MAT4x3: case GL_DOUBLE_MAT3x4: case GL_DOUBLE_MAT4x3: return 12;
			default: return 1;
		}
	}

	// locations an attribute of this type takes (a matrix, one per column)
	int columns(GLenum type)
	{
		switch (type)
		{
			case GL_FLOAT_MAT2: case GL_FLOAT_MAT2x3: case GL_FLOAT_MAT2x4: return 2;
			case GL_FLOAT_MAT3: case GL_FLOAT_MAT3x2: case GL_FLOAT_MAT3x4: return 3;
			case GL_FLOAT_MAT4: case GL_FLOAT_MAT4x2: case GL_FLOAT_MAT4x3: return 4;
			default: return 1;
		}
	}

	// The whole buffer, content-addressed in buffers/; its sha ("" if it could not be read).
	std::string save_buffer(GLuint buffer)
	{
		if (buffer == 0)
			return "";
		GLint old = geti(GL_COPY_READ_BUFFER_BINDING);
		hr_glBindBuffer(GL_COPY_READ_BUFFER, buffer);
		GLint64 size = 0;
		GLint mapped = 0;
		hr_glGetBufferParameteri64v(GL_COPY_READ_BUFFER, GL_BUFFER_SIZE, &size);
		hr_glGetBufferParameteriv(GL_COPY_READ_BUFFER, GL_BUFFER_MAPPED, &mapped);
		std::string sha;
		if (mapped)
			harness_rt::note("buffer " + std::to_string(buffer) + " is mapped at a draw: its contents are not recorded");
		else if (size > MAX_BUFFER)
			harness_rt::note("buffer " + std::to_string(buffer) + " holds " + std::to_string(size) + " bytes: too large to record");
		else
		{
			std::vector<unsigned char> data(static_cast<size_t>(size));
			if (size > 0)
				hr_glGetBufferSubData(GL_COPY_READ_BUFFER, 0, static_cast<GLsizeiptr>(size), data.data());
			sha = harness_sha1(data.data(), data.size());
			if (g_written.insert(sha).second)
				harness_rt::write_file(harness_rt::out_dir() + "/buffers/" + sha + ".bin", data.data(), data.size());
		}
		hr_glBindBuffer(GL_COPY_READ_BUFFER, static_cast<GLuint>(old));
		return sha;
	}

	std::string uniforms_json(GLuint program)
	{
		std::string out = "[";
		GLint n = 0, maxlen = 0;
		hr_glGetProgramiv(program, GL_ACTIVE_UNIFORMS, &n);
		hr_glGetProgramiv(program, GL_ACTIVE_UNIFORM_MAX_LENGTH, &maxlen);
		std::vector<char> name(static_cast<size_t>(maxlen > 0 ? maxlen : 1) + 16);
		bool first = true;
		for (GLint i = 0; i < n; ++i)
		{
			GLsizei len = 0;
			GLint size = 0;
			GLenum type = 0;
			hr_glGetActiveUniform(program, static_cast<GLuint>(i), static_cast<GLsizei>(name.size()), &len, &size, &type, name.data());
			GLuint index = static_cast<GLuint>(i);
			GLint block = -1;
			hr_glGetActiveUniformsiv(program, 1, &index, GL_UNIFORM_BLOCK_INDEX, &block);
			if (block != -1)
				continue;  // a uniform block's member: not in the default block
			std::string full(name.data(), static_cast<size_t>(len));
			std::string base = full;
			if (base.size() > 3 && base.compare(base.size() - 3, 3, "[0]") == 0)
				base.erase(base.size() - 3);
			GLint location = hr_glGetUniformLocation(program, full.c_str());
			int comps = components(type);
			std::string values;
			for (GLint e = 0; e < size; ++e)
			{
				GLint loc = e == 0 ? location : hr_glGetUniformLocation(program, (base + "[" + std::to_string(e) + "]").c_str());
				float v[16] = {0};
				if (loc >= 0)
					hr_glGetUniformfv(program, loc, v);
				for (int c = 0; c < comps; ++c)
					values += (values.empty() ? "" : ",") + harness_rt::num(v[c]);
			}
			out += std::string(first ? "" : ",") + "{\"name\":" + harness_rt::quote(base) + ",\"location\":" + std::to_string(location) + ",\"type\":" + std::to_string(type) + ",\"size\":" + std::to_string(size) + ",\"value\":[" + values + "]}";
			first = false;
		}
		return out + "]";
	}

	std::string attributes_json(GLuint program, std::set<GLuint>& buffers)
	{
		std::map<GLint, std::string> names;
		GLint n = 0, maxlen = 0;
		hr_glGetProgramiv(program, GL_ACTIVE_ATTRIBUTES, &n);
		hr_glGetProgramiv(program, GL_ACTIVE_ATTRIBUTE_MAX_LENGTH, &maxlen);
		std::vector<char> name(static_cast<size_t>(maxlen > 0 ? maxlen : 1) + 16);
		for (GLint i = 0; i < n; ++i)
		{
			GLsizei len = 0;
			GLint size = 0;
			GLenum type = 0;
			hr_glGetActiveAttrib(program, static_cast<GLuint>(i), static_cast<GLsizei>(name.size()), &len, &size, &type, name.data());
			std::string s(name.data(), static_cast<size_t>(len));
			GLint loc = hr_glGetAttribLocation(program, s.c_str());
			if (loc < 0)
				continue;  // gl_VertexID and the like
			for (int c = 0; c < columns(type) * (size > 0 ? size : 1); ++c)
				names[loc + c] = c == 0 ? s : s + "#" + std::to_string(c);
		}
		GLint max_attribs = geti(GL_MAX_VERTEX_ATTRIBS);
		std::string out = "[";
		bool first = true;
		for (GLint loc = 0; loc < max_attribs && loc < 64; ++loc)
		{
			GLint enabled = 0, size = 4, type = GL_FLOAT, normalized = 0, stride = 0, buffer = 0, divisor = 0, integer = 0;
			GLuint l = static_cast<GLuint>(loc);
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_ENABLED, &enabled);
			auto named = names.find(loc);
			if (named == names.end() && !enabled)
				continue;
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_SIZE, &size);
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_TYPE, &type);
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_NORMALIZED, &normalized);
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_STRIDE, &stride);
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_BUFFER_BINDING, &buffer);
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_DIVISOR, &divisor);
			hr_glGetVertexAttribiv(l, GL_VERTEX_ATTRIB_ARRAY_INTEGER, &integer);
			void* pointer = nullptr;
			hr_glGetVertexAttribPointerv(l, GL_VERTEX_ATTRIB_ARRAY_POINTER, &pointer);
			if (buffer)
				buffers.insert(static_cast<GLuint>(buffer));
			out += std::string(first ? "" : ",") + "{\"name\":" + (named == names.end() ? std::string("null") : harness_rt::quote(named->second)) + ",\"location\":" + std::to_string(loc) + ",\"enabled\":" + b(enabled != 0) + ",\"components\":" + std::to_string(size) + ",\"type\":" + std::to_string(type) + ",\"normalized\":" + b(normalized != 0) + ",\"integer\":" + b(integer != 0) + ",\"stride\":" + std::to_string(stride) + ",\"offset\":" + std::to_string(reinterpret_cast<size_t>(pointer)) + ",\"buffer\":" + std::to_string(buffer) + ",\"divisor\":" + std::to_string(divisor) + "}";
			first = false;
		}
		return out + "]";
	}

	void record_draw(const char* call, GLenum mode, GLint first, GLsizei count, GLsizei instances, GLenum index_type, const void* indices, GLint base_vertex)
	{
		Own own;
		int frame = harness_rt::frame();
		if (frame != g_draw_frame)
		{
			g_draw_frame = frame;
			g_draw_index = 0;
		}
		GLuint program = static_cast<GLuint>(geti(GL_CURRENT_PROGRAM));
		GLint vao = geti(GL_VERTEX_ARRAY_BINDING);
		GLint element = geti(GL_ELEMENT_ARRAY_BUFFER_BINDING);
		GLint viewport[4] = {0, 0, 0, 0};
		hr_glGetIntegerv(GL_VIEWPORT, viewport);
		GLboolean depth_mask = GL_TRUE;
		hr_glGetBooleanv(GL_DEPTH_WRITEMASK, &depth_mask);
		std::set<GLuint> buffers;
		std::string uniforms = program ? uniforms_json(program) : "[]";
		std::string attributes = program ? attributes_json(program, buffers) : "[]";
		if (index_type && element)
			buffers.insert(static_cast<GLuint>(element));
		std::string shas = "{";
		for (GLuint buf : buffers)
		{
			std::string sha = save_buffer(buf);
			if (!sha.empty())
				shas += std::string(shas.size() > 1 ? "," : "") + "\"" + std::to_string(buf) + "\":\"" + sha + "\"";
		}
		shas += "}";
		std::string line = "{\"ev\":\"draw\",\"frame\":" + std::to_string(frame) + ",\"index\":" + std::to_string(g_draw_index++) + ",\"call\":\"" + call + "\",\"mode\":" + std::to_string(mode) + ",\"first\":" + std::to_string(first) + ",\"count\":" + std::to_string(count) + ",\"instances\":" + std::to_string(instances) + ",\"index_type\":" + (index_type ? std::to_string(index_type) : std::string("null")) + ",\"index_offset\":" + std::to_string(reinterpret_cast<size_t>(indices)) + ",\"base_vertex\":" + std::to_string(base_vertex) + ",\"program\":" + std::to_string(program) + ",\"vao\":" + std::to_string(vao) + ",\"element_buffer\":" + std::to_string(element) + ",\"depth_test\":" + b(hr_glIsEnabled(GL_DEPTH_TEST)) + ",\"depth_func\":" + std::to_string(geti(GL_DEPTH_FUNC)) + ",\"depth_mask\":" + b(depth_mask) + ",\"cull_face\":" + b(hr_glIsEnabled(GL_CULL_FACE)) + ",\"cull_mode\":" + std::to_string(geti(GL_CULL_FACE_MODE)) + ",\"front_face\":" + std::to_string(geti(GL_FRONT_FACE)) + ",\"blend\":" + b(hr_glIsEnabled(GL_BLEND)) + ",\"blend_src\":" + std::to_string(geti(GL_BLEND_SRC_RGB)) + ",\"blend_dst\":" + std::to_string(geti(GL_BLEND_DST_RGB)) + ",\"depth_bits\":" + std::to_string(harness_rt::depth_bits()) + ",\"viewport\":[" + std::to_string(viewport[0]) + "," + std::to_string(viewport[1]) + "," + std::to_string(viewport[2]) + "," + std::to_string(viewport[3]) + "],\"uniforms\":" + uniforms + ",\"attributes\":" + attributes + ",\"buffers\":" + shas + "}";
		harness_rt::emit(line);
	}

	GLuint bound_buffer(GLenum target)
	{
		GLenum q = 0;
		switch (target)
		{
			case GL_ARRAY_BUFFER: q = GL_ARRAY_BUFFER_BINDING; break;
			case GL_ELEMENT_ARRAY_BUFFER: q = GL_ELEMENT_ARRAY_BUFFER_BINDING; break;
			case GL_UNIFORM_BUFFER: q = GL_UNIFORM_BUFFER_BINDING; break;
			case GL_COPY_READ_BUFFER: q = GL_COPY_READ_BUFFER_BINDING; break;
			case GL_COPY_WRITE_BUFFER: q = GL_COPY_WRITE_BUFFER_BINDING; break;
			case GL_PIXEL_PACK_BUFFER: q = GL_PIXEL_PACK_BUFFER_BINDING; break;
			case GL_PIXEL_UNPACK_BUFFER: q = GL_PIXEL_UNPACK_BUFFER_BINDING; break;
			case GL_TRANSFORM_FEEDBACK_BUFFER: q = GL_TRANSFORM_FEEDBACK_BUFFER_BINDING; break;
			case GL_SHADER_STORAGE_BUFFER: q = GL_SHADER_STORAGE_BUFFER_BINDING; break;
			case GL_DRAW_INDIRECT_BUFFER: q = GL_DRAW_INDIRECT_BUFFER_BINDING; break;
			case GL_TEXTURE_BUFFER: q = GL_TEXTURE_BUFFER_BINDING; break;
			default: return 0;
		}
		return static_cast<GLuint>(geti(q));
	}

	void buffer_data(GLuint buffer, GLenum target, GLsizeiptr size, GLenum usage, const void* data)
	{
		harness_rt::emit("{\"ev\":\"buffer_data\",\"frame\":" + std::to_string(harness_rt::frame()) + ",\"buffer\":" + std::to_string(buffer) + ",\"target\":" + std::to_string(target) + ",\"size\":" + std::to_string(static_cast<long long>(size)) + ",\"usage\":" + std::to_string(usage) + ",\"data\":" + b(data != nullptr) + "}");
	}
}

// --- what headless.cpp and the wrappers call ------------------------------------------------------
extern "C" void harness_rec_own_begin()
{
	if (g_own++ == 0)
		drain_into_pending("(before the harness's own query)");
}

extern "C" void harness_rec_own_end()
{
	if (--g_own == 0)
		drop_errors();
}

void* harness_rec_load(const char* name)
{
	return reinterpret_cast<void*>(eglGetProcAddress(name));
}

bool harness_rec_active()
{
	return g_own == 0;
}

void harness_rec_after_call(const char* name)
{
	if (g_own == 0)
		drain_into_pending(name);
}

void harness_rec_upload_values(bool program_given, GLuint program, GLint location, const char* function, bool transpose, GLsizei count, int components_, const double* values, size_t n)
{
	GLuint prog = program;
	if (!program_given)
	{
		Own own;
		prog = static_cast<GLuint>(geti(GL_CURRENT_PROGRAM));
	}
	std::string v;
	for (size_t i = 0; i < n; ++i)
		v += (i ? "," : "") + harness_rt::num(values[i]);
	harness_rt::emit("{\"ev\":\"uniform\",\"frame\":" + std::to_string(harness_rt::frame()) + ",\"program\":" + std::to_string(prog) + ",\"location\":" + std::to_string(location) + ",\"function\":\"" + function + "\",\"transpose\":" + b(transpose) + ",\"count\":" + std::to_string(count) + ",\"components\":" + std::to_string(components_) + ",\"value\":[" + v + "]}");
}

extern "C" GLenum glGetError()
{
	if (!hr_glGetError)
		hr_glGetError = reinterpret_cast<PFN_glGetError>(harness_rec_load("glGetError"));
	if (!hr_glGetError)
		return GL_NO_ERROR;
	drain_into_pending("(before glGetError)");
	GLenum e = g_pending;
	g_pending = GL_NO_ERROR;
	return e;
}

// --- hooks ----------------------------------------------------------------------------------------
void rec_before_glDrawArrays(GLenum mode, GLint first, GLsizei count) { record_draw("glDrawArrays", mode, first, count, 1, 0, nullptr, 0); }
void rec_before_glDrawArraysInstanced(GLenum mode, GLint first, GLsizei count, GLsizei n) { record_draw("glDrawArraysInstanced", mode, first, count, n, 0, nullptr, 0); }
void rec_before_glDrawArraysInstancedBaseInstance(GLenum mode, GLint first, GLsizei count, GLsizei n, GLuint) { record_draw("glDrawArraysInstancedBaseInstance", mode, first, count, n, 0, nullptr, 0); }
void rec_before_glDrawElements(GLenum mode, GLsizei count, GLenum type, const void* indices) { record_draw("glDrawElements", mode, 0, count, 1, type, indices, 0); }
void rec_before_glDrawElementsInstanced(GLenum mode, GLsizei count, GLenum type, const void* indices, GLsizei n) { record_draw("glDrawElementsInstanced", mode, 0, count, n, type, indices, 0); }
void rec_before_glDrawElementsBaseVertex(GLenum mode, GLsizei count, GLenum type, const void* indices, GLint base) { record_draw("glDrawElementsBaseVertex", mode, 0, count, 1, type, indices, base); }
void rec_before_glDrawElementsInstancedBaseVertex(GLenum mode, GLsizei count, GLenum type, const void* indices, GLsizei n, GLint base) { record_draw("glDrawElementsInstancedBaseVertex", mode, 0, count, n, type, indices, base); }
void rec_before_glDrawElementsInstancedBaseInstance(GLenum mode, GLsizei count, GLenum type, const void* indices, GLsizei n, GLuint) { record_draw("glDrawElementsInstancedBaseInstance", mode, 0, count, n, type, indices, 0); }
void rec_before_glDrawElementsInstancedBaseVertexBaseInstance(GLenum mode, GLsizei count, GLenum type, const void* indices, GLsizei n, GLint base, GLuint) { record_draw("glDrawElementsInstancedBaseVertexBaseInstance", mode, 0, count, n, type, indices, base); }
void rec_before_glDrawRangeElements(GLenum mode, GLuint, GLuint, GLsizei count, GLenum type, const void* indices) { record_draw("glDrawRangeElements", mode, 0, count, 1, type, indices, 0); }
void rec_before_glDrawRangeElementsBaseVertex(GLenum mode, GLuint, GLuint, GLsizei count, GLenum type, const void* indices, GLint base) { record_draw("glDrawRangeElementsBaseVertex", mode, 0, count, 1, type, indices, base); }

void rec_before_glClear(GLbitfield mask)
{
	harness_rt::emit("{\"ev\":\"clear\",\"frame\":" + std::to_string(harness_rt::frame()) + ",\"mask\":" + std::to_string(mask) + "}");
}

void rec_before_glBufferData(GLenum target, GLsizeiptr size, const void* data, GLenum usage)
{
	GLuint buffer;
	{
		Own own;
		buffer = bound_buffer(target);
	}
	buffer_data(buffer, target, size, usage, data);
}

void rec_before_glNamedBufferData(GLuint buffer, GLsizeiptr size, const void* data, GLenum usage)
{
	buffer_data(buffer, 0, size, usage, data);
}

void rec_after_glDeleteBuffers(GLsizei, const GLuint*) {}

void rec_after_glCreateShader(GLenum type, GLuint result)
{
	g_shader_type[result] = type;
}

void rec_after_glShaderSource(GLuint shader, GLsizei count, const GLchar* const* string, const GLint* length)
{
	std::string s;
	for (GLsizei i = 0; string && i < count; ++i)
	{
		if (!string[i])
			continue;
		if (length && length[i] >= 0)
			s.append(string[i], static_cast<size_t>(length[i]));
		else
			s.append(string[i]);
	}
	g_shader_source[shader] = s;
}

void rec_after_glCompileShader(GLuint shader)
{
	Own own;
	GLint ok = 0, len = 0;
	hr_glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
	hr_glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &len);
	std::vector<char> log(static_cast<size_t>(len > 0 ? len : 1) + 1, 0);
	GLsizei got = 0;
	if (len > 0)
		hr_glGetShaderInfoLog(shader, len, &got, log.data());
	auto type = g_shader_type.find(shader);
	harness_rt::emit("{\"ev\":\"shader\",\"frame\":" + std::to_string(harness_rt::frame()) + ",\"id\":" + std::to_string(shader) + ",\"stage\":\"" + stage_name(type == g_shader_type.end() ? 0 : type->second) + "\",\"source\":" + harness_rt::quote(g_shader_source[shader]) + ",\"compiled\":" + b(ok != 0) + ",\"log\":" + harness_rt::quote(log.data(), static_cast<size_t>(got)) + "}");
}

void rec_after_glLinkProgram(GLuint program)
{
	Own own;
	GLint ok = 0, len = 0, n = 0;
	hr_glGetProgramiv(program, GL_LINK_STATUS, &ok);
	hr_glGetProgramiv(program, GL_INFO_LOG_LENGTH, &len);
	hr_glGetProgramiv(program, GL_ATTACHED_SHADERS, &n);
	std::vector<char> log(static_cast<size_t>(len > 0 ? len : 1) + 1, 0);
	GLsizei got = 0;
	if (len > 0)
		hr_glGetProgramInfoLog(program, len, &got, log.data());
	std::vector<GLuint> shaders(static_cast<size_t>(n > 0 ? n : 1));
	GLsizei count = 0;
	if (n > 0)
		hr_glGetAttachedShaders(program, n, &count, shaders.data());
	std::string ids;
	for (GLsizei i = 0; i < count; ++i)
		ids += (i ? "," : "") + std::to_string(shaders[static_cast<size_t>(i)]);
	harness_rt::emit("{\"ev\":\"program\",\"frame\":" + std::to_string(harness_rt::frame()) + ",\"id\":" + std::to_string(program) + ",\"shaders\":[" + ids + "],\"linked\":" + b(ok != 0) + ",\"log\":" + harness_rt::quote(log.data(), static_cast<size_t>(got)) + "}");
}

void rec_after_glGetUniformLocation(GLuint program, const GLchar* name, GLint result)
{
	harness_rt::emit("{\"ev\":\"uniform_location\",\"frame\":" + std::to_string(harness_rt::frame()) + ",\"program\":" + std::to_string(program) + ",\"name\":" + harness_rt::quote(name ? name : "") + ",\"location\":" + std::to_string(result) + "}");
}
