


#include <iostream>
#include <stdexcept>

#include <GL/platform/Window.h>
#include <GL/platform/Application.h>

#include "Renderer.h"


int main(int argc, char* argv[])
{
	try
	{
		GL::platform::Window window("Assignment 3 - Going 3D", 800, 600, 24, 8, false);
		Renderer renderer(window);

		GL::platform::run(renderer);
	}
	catch (std::exception& e)
	{
		std::cout << "error: " << e.what() << std::endl;
		return -1;
	}
	catch (...)
	{
		std::cout << "unknown exception" << std::endl;
		return -128;
	}

	return 0;
}
