"""Joinery: plan and build multi-part assemblies with one robot arm."""

__version__ = "0.1.0"
