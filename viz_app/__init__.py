"""viz-app: the browser tutor (viser) and the command line around the shared core."""
