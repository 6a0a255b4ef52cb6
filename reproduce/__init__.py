"""``viz-app reproduce``: the papers' experiments rerun as independent rounds on Dask.

``runner`` (seeds, resume, the cluster), ``wind`` (in 't Veld et al. IV.B), ``mass`` (Sun et al.
V.A, V.C, VI, VII.A), ``figures`` and ``report`` (the folder written); the command line is in
``viz_app/commands/reproduce.py``.
"""
