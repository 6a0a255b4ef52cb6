"""The Compare tab: two settings, A and B, run on the same seed and compared."""
