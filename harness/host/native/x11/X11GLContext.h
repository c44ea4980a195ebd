// shader-harness headless platform layer: an EGL context (Mesa surfaceless platform) behind the
// framework's X11::GL::Context / context_scope interface. EGL stays out of the student's view.
#ifndef INCLUDED_PLATFORM_X11_GL_CONTEXT
#define INCLUDED_PLATFORM_X11_GL_CONTEXT
#pragma once
#include <utility>
#include <stdexcept>
#include <x11/platform.h>

namespace harness_headless
{
	void make_current(void* window, void* context);
	void release_current();
	void swap_buffers(void* window);
	void destroy_context(void* context);
}

namespace X11
{
	namespace GL
	{
		class Context
		{
		private:
			void* context;

		public:
			Context(const Context&) = delete;
			Context& operator =(const Context&) = delete;
			Context() : context(nullptr) {}
			explicit Context(void* context) : context(context) {}
			Context(Context&& c) : context(c.context) { c.context = nullptr; }
			~Context()
			{
				if (context)
					harness_headless::destroy_context(context);
			}
			Context& operator =(Context&& c)
			{
				using std::swap;
				swap(context, c.context);
				return *this;
			}
			void* handle() const { return context; }
		};

		template <class SurfaceType>
		struct SurfaceTypeTraits;

		template <class SurfaceType>
		class context_scope : private SurfaceTypeTraits<SurfaceType>::ContextScopeState
		{
		private:
			SurfaceType* surface;
			void* context;

		public:
			context_scope(const context_scope&) = delete;
			context_scope& operator =(const context_scope&) = delete;

			context_scope(Context& context, SurfaceType& surface)
				: SurfaceTypeTraits<SurfaceType>::ContextScopeState(surface),
				  surface(&surface),
				  context(context.handle())
			{
				harness_headless::make_current(this->surface, this->context);
			}

			~context_scope() { harness_headless::release_current(); }

			void bind(SurfaceType& surface)
			{
				this->surface = &surface;
				harness_headless::make_current(this->surface, context);
			}

			void setSwapInterval(int) {}

			void swapBuffers() { harness_headless::swap_buffers(surface); }
		};
	}
}

#endif  // INCLUDED_PLATFORM_X11_GL_CONTEXT
