// shader-harness recorder: what the generated wrappers (recorder_gen.cpp) call.
#pragma once
#include <GL/gl.h>
#include <cstddef>

void* harness_rec_load(const char* name);        // the driver's function (eglGetProcAddress)
bool harness_rec_active();                       // false while the recorder runs its own queries
void harness_rec_after_call(const char* name);   // takes the error the program's call raised
void harness_rec_load_all();
void harness_rec_upload_values(bool program_given, GLuint program, GLint location, const char* function, bool transpose,
                               GLsizei count, int components, const double* values, size_t n);

template <class T>
void harness_rec_upload(bool program_given, GLuint program, GLint location, const char* function, bool transpose,
                        GLsizei count, int components, const T* value)
{
	size_t n = (count > 0 && value) ? static_cast<size_t>(count) * static_cast<size_t>(components) : 0;
	if (n > 65536)
		n = 65536;  // a bound on what one event holds; the call itself is forwarded whole
	double buf[64];
	double* v = n <= 64 ? buf : new double[n];
	for (size_t i = 0; i < n; ++i)
		v[i] = static_cast<double>(value[i]);
	harness_rec_upload_values(program_given, program, location, function, transpose, count, components, v, n);
	if (v != buf)
		delete[] v;
}
