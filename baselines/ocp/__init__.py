"""The thesis' optimal control problems, each solved with the PTR engine of ``baselines.scp``."""
