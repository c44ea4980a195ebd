#include <iostream>
#include <stdexcept>

#include <GL/platform/Application.h>
#include <GL/platform/Window.h>

#include "Renderer.h"

int main(int argc, char* argv[])
{
	try
	{
		GL::platform::Window window("Assignment 3 - Going 3D", 1024, 768, 24, 8, false);
		Renderer renderer(window);
		window.attach(static_cast<GL::platform::DisplayHandler*>(&renderer));
		GL::platform::run(renderer);
	}
	catch (std::exception& e)
	{
		std::cout << "error: " << e.what() << std::endl;
		return -1;
	}
	return 0;
}
