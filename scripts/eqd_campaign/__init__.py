"""The campaign tool behind scripts/campaign.py (its docstring describes the tool; its comment lists the modules)."""
