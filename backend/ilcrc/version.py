"""The package's version: what a stored run records as its engine's (`RunResult.engine_version`) and what
/api/health reports. A leaf, so that the engine and the service read it without importing the package root."""

__all__ = ["__version__"]

__version__ = "0.1.0"
