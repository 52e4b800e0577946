"""The analysis behind scripts/analyse.py (its docstring describes the outputs; its comment lists the modules)."""
