// shader-harness headless platform layer: replaces the framework's x11/platform.h in the
// harness's scratch copy. No X server: only what the interface headers need from X11 (the key
// symbols of X11Input.h) and size_t, which InputHandler.h used to get from Xlib.
#ifndef INCLUDED_PLATFORM_X11
#define INCLUDED_PLATFORM_X11
#pragma once
#include <cstddef>
#include <stddef.h>
#include <X11/keysym.h>
#endif
