"""Parametric CAD (trimesh): the parts of a prototype as watertight meshes, with mass properties."""
