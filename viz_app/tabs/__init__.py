"""One folder a tab: the tab, its controls and its panels. A tab imports only shared parts."""
