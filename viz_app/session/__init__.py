"""One browser tab's session: it composes the tabs, the guided tour and the noise-model tools."""
