"""The running process: progress reporting and the Numba thread budget."""
