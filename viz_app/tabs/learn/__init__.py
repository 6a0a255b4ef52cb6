"""The Learn tab: each filter stage with the papers' equations, the step's numbers and questions."""
