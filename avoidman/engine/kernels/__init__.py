"""Compiled (numba) kernels of the analysis and of the indices the GA scores (imported lazily)."""
