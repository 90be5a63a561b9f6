"""The restaurant's exact planners: the C++ ``native`` A* and the pure-Python ``python`` oracle."""
