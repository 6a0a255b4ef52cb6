"""GUI panels of the app: the wind panel (this package) and the mass panel."""
