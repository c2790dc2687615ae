"""The bundled meshes, made by scripts/make_models.py (installed as package data)."""
