"""Designed parts: the design arithmetic of a part from its own figures (pure Python, no simulator)."""
