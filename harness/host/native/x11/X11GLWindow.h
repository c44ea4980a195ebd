// shader-harness headless platform layer: the framework's X11::GL::Window as an EGL pbuffer of
// the size the harness chooses (the run loop sends resize(w, h) first, as X11's ConfigureNotify does).
#ifndef INCLUDED_X11_GL_WINDOW
#define INCLUDED_X11_GL_WINDOW
#pragma once
#include <memory>
#include <stdexcept>
#include <x11/platform.h>
#include <GL/platform/DisplayHandler.h>
#include <GL/platform/InputHandler.h>
#include <GL/platform/Renderer.h>
#include "X11GLContext.h"

namespace X11
{
	namespace GL
	{
		void run(::GL::platform::Renderer& renderer, ::GL::platform::ConsoleHandler* console_handler);

		class Window
		{
			friend class WindowContextScopeState;
			friend void run(::GL::platform::Renderer& renderer, ::GL::platform::ConsoleHandler* console_handler);

		public:
			int requested_width, requested_height, depth_bits, stencil_bits;
			::GL::platform::DisplayHandler* display_handler;
			::GL::platform::MouseInputHandler* mouse_handler;
			::GL::platform::KeyboardInputHandler* keyboard_handler;

			Window(const Window&) = delete;
			Window& operator =(const Window&) = delete;

			Window(const char* title, int width, int height, int depth_buffer_bits = 0, int stencil_buffer_bits = 0, bool stereo = false);
			~Window();

			void title(const char* title);
			void resize(int width, int height);
			Context createContext(int version_major, int version_minor, bool debug = false);

			void attach(::GL::platform::DisplayHandler* display_handler);
			void attach(::GL::platform::MouseInputHandler* mouse_handler);
			void attach(::GL::platform::KeyboardInputHandler* keyboard_handler);
		};

		class WindowContextScopeState
		{
		public:
			WindowContextScopeState(Window&) {}
		};

		template <>
		struct SurfaceTypeTraits<Window>
		{
			typedef WindowContextScopeState ContextScopeState;
		};
	}
}

#endif  // INCLUDED_X11_GL_WINDOW
