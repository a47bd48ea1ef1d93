"""The package version (one place; ``pyproject.toml`` repeats it and ``tests/test_project.py`` holds them equal)."""

__version__ = "0.1.0"
