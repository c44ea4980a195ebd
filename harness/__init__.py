"""shader-harness: grades students' GLSL shader pairs for Assignment 3 "Going 3D"."""

__version__ = "0.1.0"
