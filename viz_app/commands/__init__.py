"""Command-line glue: argparse options and runs of ``viz-app estimate`` and ``viz-app simulate``."""
