"""The package version, defined once (pyproject.toml reads it; ``droploon --version`` and datasets report it)."""
__version__ = "0.1.0"
