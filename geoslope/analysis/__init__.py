"""Comparing results: variants against a baseline, FS agreement, surface distance."""
