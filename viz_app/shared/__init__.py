"""What several tabs use: the app's data, shared runs, the tab's guard, playback, figures."""
