"""The GLSL chunks: one function per lecture formula (installed as package data)."""
