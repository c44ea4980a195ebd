// A hand-in's Renderer on the framework's own x11 layer, without its main(): resize first (an X
// server without a window manager sends no ConfigureNotify), N frames, then the back buffer of the
// last frame (glReadPixels after swapBuffers(); llvmpipe keeps it) as a binary PPM, top row first.
// usage: driver FRAMES OUT.ppm   (run from the hand-in's rtg/ folder, under xvfb-run)
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <GL/platform/Window.h>

#include "Renderer.h"

int main(int argc, char* argv[])
{
	if (argc != 3)
	{
		std::fprintf(stderr, "usage: driver FRAMES OUT.ppm\n");
		return 2;
	}
	const int frames = std::atoi(argv[1]);
	const int width = 800, height = 600;
	GL::platform::Window window("handin", width, height, 24, 8, false);
	Renderer renderer(window);
	renderer.resize(width, height);
	for (int i = 0; i < frames; ++i)
		renderer.render();

	std::vector<unsigned char> pixels(width * height * 3);
	glReadBuffer(GL_BACK);
	glPixelStorei(GL_PACK_ALIGNMENT, 1);
	glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, pixels.data());
	std::FILE* out = std::fopen(argv[2], "wb");
	if (!out)
		return 1;
	std::fprintf(out, "P6 %d %d 255\n", width, height);
	for (int y = height - 1; y >= 0; --y)
		std::fwrite(&pixels[y * width * 3], 1, width * 3, out);
	std::fclose(out);
	return 0;
}
