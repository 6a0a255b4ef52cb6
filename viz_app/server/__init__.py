"""The viser server: one session per browser tab, its HTTP routes, links, presets, classroom
mode and the files a tab can switch to."""
