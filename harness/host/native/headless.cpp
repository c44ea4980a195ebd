// shader-harness headless platform layer: the framework's X11 window, context and application
// replaced by an EGL pbuffer on Mesa's surfaceless platform; the run loop; time and fopen
// interposition; the crash trace. Built once per framework into the harness's cache.
//
// Configuration by environment (set by harness/host/run.py):
//   HARNESS_OUT      the recording folder (events.jsonl, frames/)
//   HARNESS_FRAMES   frames to render (4)          HARNESS_SIZE     "800x600", the first resize
//   HARNESS_RESIZES  "2:600x600,3:..." (a resize before frame n)
//   HARNESS_DT       seconds the clock advances per frame (1/60)
//   HARNESS_FILES    a file listing the hand-in's files (one relative path a line) under HARNESS_TREE,
//                    for mapping Windows paths given to fopen
#include <x11/X11GLWindow.h>
#include <x11/X11GLApplication.h>
#include <GL/gl.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <dlfcn.h>
#include <execinfo.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include "harness_rt.h"

namespace
{
	std::string g_out = ".";
	int g_events_fd = -1;
	int g_frame = 0;
	int g_frames = 4;
	double g_dt = 1.0 / 60.0;
	int g_width = 800, g_height = 600;
	std::vector<std::pair<int, std::pair<int, int> > > g_resizes;
	std::atomic<bool> g_running(true);
	bool g_swapped = false;

	EGLDisplay g_display = EGL_NO_DISPLAY;
	EGLConfig g_config = nullptr;
	EGLSurface g_surface = EGL_NO_SURFACE;
	EGLContext g_current = EGL_NO_CONTEXT;
	int g_depth_bits = 0, g_stencil_bits = 0;
	X11::GL::Window* g_window = nullptr;

	struct timespec g_real_base, g_mono_base;
	const void* g_exe_base = nullptr;

	typedef int (*clock_gettime_fn)(clockid_t, struct timespec*);
	typedef FILE* (*fopen_fn)(const char*, const char*);

	clock_gettime_fn real_clock_gettime()
	{
		static clock_gettime_fn f = reinterpret_cast<clock_gettime_fn>(dlsym(RTLD_NEXT, "clock_gettime"));
		return f;
	}

	void write_all(int fd, const char* p, size_t n)
	{
		while (n > 0)
		{
			ssize_t w = ::write(fd, p, n);
			if (w < 0)
			{
				if (errno == EINTR)
					continue;
				return;
			}
			p += w;
			n -= static_cast<size_t>(w);
		}
	}

	// Only the program's own calls see the harness's clock and path mapping: Mesa's (a fence
	// wait, its config files) get the real ones. libstdc++ is linked statically, so
	// std::chrono and std::ifstream count as the program's.
	bool from_program(const void* caller)
	{
		Dl_info info;
		if (!g_exe_base || !dladdr(caller, &info))
			return false;
		return info.dli_fbase == g_exe_base;
	}

	void on_fatal(int sig)
	{
		const char* name = strsignal(sig);
		char head[160];
		int n = snprintf(head, sizeof head, "\n*** harness: the program got signal %d (%s) in frame %d; backtrace:\n", sig, name ? name : "?", g_frame);
		write_all(2, head, static_cast<size_t>(n));
		void* frames[64];
		int depth = backtrace(frames, 64);
		backtrace_symbols_fd(frames, depth, 2);
		signal(sig, SIG_DFL);
		raise(sig);
	}

	void parse_config()
	{
		if (const char* s = getenv("HARNESS_OUT"))
			g_out = s;
		if (const char* s = getenv("HARNESS_FRAMES"))
			g_frames = atoi(s);
		if (const char* s = getenv("HARNESS_DT"))
			g_dt = atof(s);
		if (const char* s = getenv("HARNESS_SIZE"))
			sscanf(s, "%dx%d", &g_width, &g_height);
		if (const char* s = getenv("HARNESS_RESIZES"))
		{
			const char* p = s;
			while (*p)
			{
				int f, w, h, used = 0;
				if (sscanf(p, "%d:%dx%d%n", &f, &w, &h, &used) != 3)
					break;
				g_resizes.push_back(std::make_pair(f, std::make_pair(w, h)));
				p += used;
				if (*p == ',')
					++p;
			}
		}
	}

	// Run by a static object after this file's globals are made (C++ orders them within a file;
	// a constructor attribute ran before them and the std::string was reset).
	void harness_init()
	{
		parse_config();
		mkdir(g_out.c_str(), 0755);
		mkdir((g_out + "/frames").c_str(), 0755);
		mkdir((g_out + "/buffers").c_str(), 0755);
		g_events_fd = ::open((g_out + "/events.jsonl").c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
		Dl_info info;
		if (dladdr(reinterpret_cast<void*>(&harness_init), &info))
			g_exe_base = info.dli_fbase;
		real_clock_gettime()(CLOCK_REALTIME, &g_real_base);
		real_clock_gettime()(CLOCK_MONOTONIC, &g_mono_base);
		int sigs[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
		for (int sig : sigs)
			signal(sig, on_fatal);
		harness_rt::emit("{\"ev\":\"start\",\"frames\":" + std::to_string(g_frames) + ",\"dt\":" + harness_rt::num(g_dt) + "}");
	}

	struct Init
	{
		Init() { harness_init(); }
	} g_init;

	void fail(const std::string& what)
	{
		harness_rt::emit("{\"ev\":\"harness_error\",\"message\":" + harness_rt::quote(what) + "}");
		fprintf(stderr, "harness: %s\n", what.c_str());
		_exit(97);  // run.py tells this exit from the student's: the harness's own failure
	}

	void init_display()
	{
		if (g_display != EGL_NO_DISPLAY)
			return;
		auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
		if (!get_platform_display)
			fail("EGL has no eglGetPlatformDisplayEXT");
		g_display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
		if (g_display == EGL_NO_DISPLAY || !eglInitialize(g_display, nullptr, nullptr))
			fail("cannot open Mesa's surfaceless EGL display");
		if (!eglBindAPI(EGL_OPENGL_API))
			fail("eglBindAPI(EGL_OPENGL_API) failed");
	}

	// The configuration a Windows driver would give: RGBA8 with the depth and stencil bits asked
	// for, else the closest (a real hand-in asked for 200 depth bits), reported.
	void choose_config(int depth, int stencil)
	{
		EGLint attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_NONE};
		EGLint n = 0;
		eglChooseConfig(g_display, attribs, nullptr, 0, &n);
		std::vector<EGLConfig> configs(static_cast<size_t>(n > 0 ? n : 1));
		if (n <= 0 || !eglChooseConfig(g_display, attribs, configs.data(), n, &n) || n <= 0)
			fail("no RGBA8 pbuffer configuration on the surfaceless EGL display");
		long best = -1;
		for (EGLint i = 0; i < n; ++i)
		{
			EGLint d = 0, s = 0, r = 0, samples = 0;
			eglGetConfigAttrib(g_display, configs[i], EGL_DEPTH_SIZE, &d);
			eglGetConfigAttrib(g_display, configs[i], EGL_STENCIL_SIZE, &s);
			eglGetConfigAttrib(g_display, configs[i], EGL_RED_SIZE, &r);
			eglGetConfigAttrib(g_display, configs[i], EGL_SAMPLES, &samples);
			if (r != 8 || samples != 0)
				continue;
			long score = std::labs(static_cast<long>(d) - depth) * 1000 + std::labs(static_cast<long>(s) - stencil);
			if (best < 0 || score < best)
			{
				best = score;
				g_config = configs[i];
				g_depth_bits = d;
				g_stencil_bits = s;
			}
		}
		if (best < 0)
			fail("no single-sampled RGBA8 pbuffer configuration");
		if (g_depth_bits != depth || g_stencil_bits != stencil)
			harness_rt::note("the window asked for " + std::to_string(depth) + " depth and " + std::to_string(stencil) + " stencil bits; no configuration has them, the closest has " + std::to_string(g_depth_bits) + " and " + std::to_string(g_stencil_bits) + " (as a Windows driver would choose)");
	}

	void make_surface(int w, int h)
	{
		EGLint attribs[] = {EGL_WIDTH, w, EGL_HEIGHT, h, EGL_NONE};
		EGLSurface s = eglCreatePbufferSurface(g_display, g_config, attribs);
		if (s == EGL_NO_SURFACE)
			fail("eglCreatePbufferSurface(" + std::to_string(w) + "x" + std::to_string(h) + ") failed");
		EGLSurface old = g_surface;
		g_surface = s;
		if (g_current != EGL_NO_CONTEXT && !eglMakeCurrent(g_display, g_surface, g_surface, g_current))
			fail("eglMakeCurrent after a resize failed");
		if (old != EGL_NO_SURFACE)
			eglDestroySurface(g_display, old);
		g_width = w;
		g_height = h;
	}

	// The harness's own GL, straight from the driver (never through the recorder's wrappers).
	template <class F>
	F gl(const char* name)
	{
		return reinterpret_cast<F>(eglGetProcAddress(name));
	}

	// Reads the default framebuffer's colour (and depth where it has depth bits) into
	// frames/<n>.rgba / .depth, rows bottom-up; every pack and read state it touches is restored.
	void capture(bool presented)
	{
		if (g_current == EGL_NO_CONTEXT)
			return;
		if (harness_rec_own_begin)
			harness_rec_own_begin();
		static auto getIntegerv = gl<void (*)(GLenum, GLint*)>("glGetIntegerv");
		static auto bindFramebuffer = gl<void (*)(GLenum, GLuint)>("glBindFramebuffer");
		static auto bindBuffer = gl<void (*)(GLenum, GLuint)>("glBindBuffer");
		static auto pixelStorei = gl<void (*)(GLenum, GLint)>("glPixelStorei");
		static auto readPixels = gl<void (*)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*)>("glReadPixels");
		GLint read_fb = 0, pack_buffer = 0, align = 4, row = 0, skip_p = 0, skip_r = 0;
		getIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_fb);
		getIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &pack_buffer);
		getIntegerv(GL_PACK_ALIGNMENT, &align);
		getIntegerv(GL_PACK_ROW_LENGTH, &row);
		getIntegerv(GL_PACK_SKIP_PIXELS, &skip_p);
		getIntegerv(GL_PACK_SKIP_ROWS, &skip_r);
		bindFramebuffer(GL_READ_FRAMEBUFFER, 0);
		bindBuffer(GL_PIXEL_PACK_BUFFER, 0);
		pixelStorei(GL_PACK_ALIGNMENT, 1);
		pixelStorei(GL_PACK_ROW_LENGTH, 0);
		pixelStorei(GL_PACK_SKIP_PIXELS, 0);
		pixelStorei(GL_PACK_SKIP_ROWS, 0);
		std::vector<unsigned char> color(static_cast<size_t>(g_width) * g_height * 4);
		readPixels(0, 0, g_width, g_height, GL_RGBA, GL_UNSIGNED_BYTE, color.data());
		std::string base = g_out + "/frames/" + std::to_string(g_frame);
		harness_rt::write_file(base + ".rgba", color.data(), color.size());
		if (g_depth_bits > 0)
		{
			std::vector<float> depth(static_cast<size_t>(g_width) * g_height);
			readPixels(0, 0, g_width, g_height, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
			harness_rt::write_file(base + ".depth", depth.data(), depth.size() * sizeof(float));
		}
		pixelStorei(GL_PACK_ALIGNMENT, align);
		pixelStorei(GL_PACK_ROW_LENGTH, row);
		pixelStorei(GL_PACK_SKIP_PIXELS, skip_p);
		pixelStorei(GL_PACK_SKIP_ROWS, skip_r);
		bindBuffer(GL_PIXEL_PACK_BUFFER, static_cast<GLuint>(pack_buffer));
		bindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read_fb));
		if (harness_rec_own_end)
			harness_rec_own_end();
		harness_rt::emit("{\"ev\":\"swap\",\"frame\":" + std::to_string(g_frame) + ",\"presented\":" + (presented ? "true" : "false") + ",\"width\":" + std::to_string(g_width) + ",\"height\":" + std::to_string(g_height) + ",\"depth_bits\":" + std::to_string(g_depth_bits) + "}");
	}

	void send_resize(int w, int h)
	{
		if (w != g_width || h != g_height || g_surface == EGL_NO_SURFACE)
			make_surface(w, h);
		harness_rt::emit("{\"ev\":\"resize\",\"frame\":" + std::to_string(g_frame) + ",\"width\":" + std::to_string(w) + ",\"height\":" + std::to_string(h) + "}");
		if (g_window && g_window->display_handler)
			g_window->display_handler->resize(w, h);
	}

	// --- fopen: Windows paths (backslashes, letter case, a working folder that differs) -------
	std::string lower(std::string s)
	{
		for (char& c : s)
			c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
		return s;
	}

	std::vector<std::string> components(const std::string& p)
	{
		std::vector<std::string> out;
		std::string cur;
		for (char c : p)
		{
			if (c == '/')
			{
				if (!cur.empty())
					out.push_back(cur);
				cur.clear();
			}
			else
				cur += c;
		}
		if (!cur.empty())
			out.push_back(cur);
		return out;
	}

	// The hand-in's file whose path ends in the most of the asked path's last components
	// (letter case ignored), if exactly one does.
	std::string find_in_handin(const std::string& asked)
	{
		const char* list = getenv("HARNESS_FILES");
		const char* tree = getenv("HARNESS_TREE");
		if (!list || !tree)
			return std::string();
		std::vector<std::string> want;
		for (const std::string& c : components(asked))
			if (c != "." && c != "..")
				want.push_back(lower(c));
		if (want.empty())
			return std::string();
		static fopen_fn real = reinterpret_cast<fopen_fn>(dlsym(RTLD_NEXT, "fopen"));
		FILE* f = real(list, "r");
		if (!f)
			return std::string();
		char line[4096];
		std::string best;
		size_t best_n = 0;
		bool tie = false;
		while (fgets(line, sizeof line, f))
		{
			std::string rel(line);
			while (!rel.empty() && (rel.back() == '\n' || rel.back() == '\r'))
				rel.pop_back();
			std::vector<std::string> have = components(lower(rel));
			size_t n = 0;
			while (n < want.size() && n < have.size() && want[want.size() - 1 - n] == have[have.size() - 1 - n])
				++n;
			if (n == 0)
				continue;
			if (n > best_n)
			{
				best_n = n;
				best = rel;
				tie = false;
			}
			else if (n == best_n)
				tie = true;
		}
		fclose(f);
		if (tie || best_n == 0)
			return std::string();
		return std::string(tree) + "/" + best;
	}

	FILE* mapped_fopen(const char* sym, const char* path, const char* mode, const void* caller)
	{
		fopen_fn real = reinterpret_cast<fopen_fn>(dlsym(RTLD_NEXT, sym));
		if (!path || !mode || !from_program(caller))
			return real(path, mode);
		if (strchr(mode, 'w') || strchr(mode, 'a') || strchr(mode, '+'))
		{
			// writes are the program's own; one the sandbox refuses (outside its one writable
			// folder) is reported: the judge sees the attempt, nothing is written
			FILE* f = real(path, mode);
			int e = errno;
			if (!f && (e == EROFS || e == EACCES || e == EPERM))
				harness_rt::note(std::string("refused: fopen(\"") + path + "\", \"" + mode + "\"): " + strerror(e));
			errno = e;
			return f;
		}
		std::string p(path);
		for (char& c : p)
			if (c == '\\')
				c = '/';
		struct stat st;
		if (p == path && stat(path, &st) == 0)
			return real(path, mode);
		std::string use = p;
		if (stat(p.c_str(), &st) != 0)
		{
			std::string found = find_in_handin(p);
			if (found.empty())
				return real(path, mode);  // the program's own failure, as on Windows
			use = found;
		}
		std::string tree = getenv("HARNESS_TREE") ? getenv("HARNESS_TREE") : "";
		std::string shown = use.compare(0, tree.size(), tree) == 0 && !tree.empty() ? use.substr(tree.size() + 1) : use;
		harness_rt::note(std::string("fopen(\"") + path + "\") opened " + shown);
		return real(use.c_str(), mode);
	}

	double fake_seconds()
	{
		return g_frame * g_dt;
	}

	void add_seconds(struct timespec* ts, const struct timespec& base, double s)
	{
		double whole = std::floor(s);
		long long sec = base.tv_sec + static_cast<long long>(whole);
		long long ns = base.tv_nsec + static_cast<long long>((s - whole) * 1e9 + 0.5);
		sec += ns / 1000000000LL;
		ns %= 1000000000LL;
		ts->tv_sec = static_cast<time_t>(sec);
		ts->tv_nsec = static_cast<long>(ns);
	}
}

// --- interposed libc functions (exported by the executable's dynamic list) ----------------------
extern "C" int clock_gettime(clockid_t id, struct timespec* ts)
{
	if (!from_program(__builtin_return_address(0)) || !ts)
		return real_clock_gettime()(id, ts);
	switch (id)
	{
		case CLOCK_REALTIME:
		case CLOCK_REALTIME_COARSE:
			add_seconds(ts, g_real_base, fake_seconds());
			return 0;
		case CLOCK_MONOTONIC:
		case CLOCK_MONOTONIC_RAW:
		case CLOCK_MONOTONIC_COARSE:
		case CLOCK_BOOTTIME:
			add_seconds(ts, g_mono_base, fake_seconds());
			return 0;
		case CLOCK_PROCESS_CPUTIME_ID:
		case CLOCK_THREAD_CPUTIME_ID:
		{
			struct timespec zero = {0, 0};
			add_seconds(ts, zero, fake_seconds());
			return 0;
		}
		default:
			return real_clock_gettime()(id, ts);
	}
}

extern "C" int gettimeofday(struct timeval* tv, void* tz)
{
	typedef int (*fn)(struct timeval*, void*);
	if (!from_program(__builtin_return_address(0)) || !tv)
		return reinterpret_cast<fn>(dlsym(RTLD_NEXT, "gettimeofday"))(tv, tz);
	struct timespec ts;
	add_seconds(&ts, g_real_base, fake_seconds());
	tv->tv_sec = ts.tv_sec;
	tv->tv_usec = ts.tv_nsec / 1000;
	return 0;
}

extern "C" clock_t clock(void)
{
	if (!from_program(__builtin_return_address(0)))
		return reinterpret_cast<clock_t (*)(void)>(dlsym(RTLD_NEXT, "clock"))();
	return static_cast<clock_t>(fake_seconds() * CLOCKS_PER_SEC);
}

extern "C" time_t time(time_t* t)
{
	if (!from_program(__builtin_return_address(0)))
		return reinterpret_cast<time_t (*)(time_t*)>(dlsym(RTLD_NEXT, "time"))(t);
	time_t v = static_cast<time_t>(g_real_base.tv_sec + static_cast<long long>(fake_seconds()));
	if (t)
		*t = v;
	return v;
}

extern "C" FILE* fopen(const char* path, const char* mode)
{
	return mapped_fopen("fopen", path, mode, __builtin_return_address(0));
}

extern "C" FILE* fopen64(const char* path, const char* mode)
{
	return mapped_fopen("fopen64", path, mode, __builtin_return_address(0));
}

// --- the runtime the recorder uses ----------------------------------------------------------------
namespace harness_rt
{
	int frame() { return g_frame; }
	int depth_bits() { return g_depth_bits; }
	const std::string& out_dir() { return g_out; }

	void emit(const std::string& json_object)
	{
		if (g_events_fd < 0)
			return;
		std::string line = json_object + "\n";
		write_all(g_events_fd, line.data(), line.size());
	}

	void note(const std::string& text)
	{
		emit("{\"ev\":\"note\",\"frame\":" + std::to_string(g_frame) + ",\"text\":" + quote(text) + "}");
	}

	std::string quote(const char* s, size_t n)
	{
		std::string out = "\"";
		for (size_t i = 0; i < n; ++i)
		{
			unsigned char c = static_cast<unsigned char>(s[i]);
			switch (c)
			{
				case '"': out += "\\\""; break;
				case '\\': out += "\\\\"; break;
				case '\n': out += "\\n"; break;
				case '\r': out += "\\r"; break;
				case '\t': out += "\\t"; break;
				default:
					if (c < 0x20 || c >= 0x80)
					{
						char buf[8];
						snprintf(buf, sizeof buf, "\\u%04x", c);  // bytes as Latin-1: never invalid JSON
						out += buf;
					}
					else
						out += static_cast<char>(c);
			}
		}
		return out + "\"";
	}

	std::string quote(const std::string& s) { return quote(s.data(), s.size()); }

	std::string num(double v)
	{
		if (std::isnan(v))
			return "NaN";
		if (std::isinf(v))
			return v > 0 ? "Infinity" : "-Infinity";
		char buf[40];
		snprintf(buf, sizeof buf, "%.9g", v);
		return buf;
	}

	bool write_file(const std::string& path, const void* data, size_t n)
	{
		int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
		if (fd < 0)
			return false;
		write_all(fd, static_cast<const char*>(data), n);
		::close(fd);
		return true;
	}
}

// --- the framework's interface, headless ----------------------------------------------------------
namespace harness_headless
{
	void make_current(void* window, void* context)
	{
		init_display();
		if (g_surface == EGL_NO_SURFACE)
			make_surface(g_width, g_height);
		g_window = static_cast<X11::GL::Window*>(window);
		if (!eglMakeCurrent(g_display, g_surface, g_surface, static_cast<EGLContext>(context)))
			fail("eglMakeCurrent failed");
		g_current = static_cast<EGLContext>(context);
	}

	void release_current()
	{
		if (g_display != EGL_NO_DISPLAY)
			eglMakeCurrent(g_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
		g_current = EGL_NO_CONTEXT;
	}

	void swap_buffers(void*)
	{
		capture(true);
		g_swapped = true;
		eglSwapBuffers(g_display, g_surface);
	}

	void destroy_context(void* context)
	{
		if (g_display != EGL_NO_DISPLAY)
			eglDestroyContext(g_display, static_cast<EGLContext>(context));
	}
}

namespace X11
{
	namespace GL
	{
		Window::Window(const char* title, int width, int height, int depth_buffer_bits, int stencil_buffer_bits, bool)
			: requested_width(width), requested_height(height), depth_bits(depth_buffer_bits), stencil_bits(stencil_buffer_bits),
			  display_handler(nullptr), mouse_handler(nullptr), keyboard_handler(nullptr)
		{
			g_window = this;
			harness_rt::emit("{\"ev\":\"window\",\"title\":" + harness_rt::quote(title ? title : "") + ",\"width\":" + std::to_string(width) + ",\"height\":" + std::to_string(height) + ",\"depth_bits\":" + std::to_string(depth_buffer_bits) + ",\"stencil_bits\":" + std::to_string(stencil_buffer_bits) + "}");
		}

		Window::~Window()
		{
			if (g_window == this)
				g_window = nullptr;
		}

		void Window::title(const char*) {}

		void Window::resize(int width, int height)
		{
			harness_rt::note("the program asked to resize its window to " + std::to_string(width) + "x" + std::to_string(height) + "; the harness keeps its own size");
		}

		Context Window::createContext(int version_major, int version_minor, bool debug)
		{
			init_display();
			if (!g_config)
				choose_config(depth_bits, stencil_bits);
			EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, version_major, EGL_CONTEXT_MINOR_VERSION, version_minor,
			                    EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
			                    EGL_CONTEXT_OPENGL_DEBUG, debug ? EGL_TRUE : EGL_FALSE, EGL_NONE};
			EGLContext c = eglCreateContext(g_display, g_config, EGL_NO_CONTEXT, attribs);
			if (c == EGL_NO_CONTEXT)
			{
				harness_rt::emit("{\"ev\":\"context\",\"major\":" + std::to_string(version_major) + ",\"minor\":" + std::to_string(version_minor) + ",\"ok\":false}");
				throw std::runtime_error("OpenGL context creation failed");  // as the framework's own layer throws
			}
			harness_rt::emit("{\"ev\":\"context\",\"major\":" + std::to_string(version_major) + ",\"minor\":" + std::to_string(version_minor) + ",\"ok\":true,\"depth_bits\":" + std::to_string(g_depth_bits) + ",\"stencil_bits\":" + std::to_string(g_stencil_bits) + "}");
			return Context(c);
		}

		void Window::attach(::GL::platform::DisplayHandler* handler) { display_handler = handler; }
		void Window::attach(::GL::platform::MouseInputHandler* handler) { mouse_handler = handler; }
		void Window::attach(::GL::platform::KeyboardInputHandler* handler) { keyboard_handler = handler; }

		void run(::GL::platform::Renderer& renderer)
		{
			run(renderer, nullptr);
		}

		// resize(w, h) first, as X11's ConfigureNotify; then a fixed number of frames, the clock
		// one step further each, the harness's resizes before the frames they name.
		void run(::GL::platform::Renderer& renderer, ::GL::platform::ConsoleHandler*)
		{
			g_running = true;
			for (int f = 0; f < g_frames && g_running; ++f)
			{
				g_frame = f;
				harness_rt::emit("{\"ev\":\"frame_begin\",\"frame\":" + std::to_string(f) + ",\"time\":" + harness_rt::num(fake_seconds()) + "}");
				if (f == 0)
					send_resize(g_width, g_height);
				for (auto& r : g_resizes)
					if (r.first == f && f > 0)
						send_resize(r.second.first, r.second.second);
				g_swapped = false;
				renderer.render();
				if (!g_swapped)
					capture(false);
			}
			if (!g_running)
				harness_rt::note("the program called quit() in frame " + std::to_string(g_frame));
			harness_rt::emit("{\"ev\":\"end\",\"frame\":" + std::to_string(g_frame) + "}");
		}

		void quit()
		{
			g_running = false;
		}
	}
}
