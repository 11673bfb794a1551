"""Designed parts: the design arithmetic of one part per module (pure Python/numpy/scipy, no pybullet)."""
