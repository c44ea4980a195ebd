


#include <iostream>
#include <stdexcept>

#include <GL/platform/Window.h>
#include <GL/platform/Application.h>

#include "Renderer.h"


int main(int argc, char* argv[])
{
	try
	{
		GL::platform::Window window("Assignment 3: three octahedra", 800, 600, 24, 0, false);
		Renderer renderer(window);

		GL::platform::run(renderer);
	}
	catch (std::exception& e)
	{
		std::cerr << "error: " << e.what() << std::endl;
		return -1;
	}

	return 0;
}
