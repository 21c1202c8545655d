"""The version of auvform (read by hatch at build time)."""

__version__ = "0.1.0"
