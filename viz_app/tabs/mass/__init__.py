"""The Mass tab: Sun et al.'s particle filter for mass and thrust, its cloud and evidence."""
