"""The lecture's figures as scene files (see lighting_demo/apps/figures.py)."""
