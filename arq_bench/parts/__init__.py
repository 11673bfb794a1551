"""Designed parts: the pure design arithmetic of the prototype's parts (one module per part)."""
