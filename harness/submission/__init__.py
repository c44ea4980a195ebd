"""A hand-in as files: safe unpacking, finding the shader pair (files, C++ literals, #include), and
the source text with its line map."""
