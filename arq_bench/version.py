"""The package's version: a leaf module, so that what stamps its output with it (the URDF stamp,
the validation report) need not import the package root (which re-exports the onboard API)."""

__version__ = "0.1.0"
