"""The Export tab: the estimates as CSV or JSON, a screenshot, a scene recording."""
