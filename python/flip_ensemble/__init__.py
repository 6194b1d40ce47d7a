"""Runs `flip bake` members of an ensemble and Blender render chunks as Ray
tasks, or in a local pool of processes, for the `flip ensemble` and
`flip render-farm` commands (docs/ensembles.md).

The `flip` binary plans (which members, which scenes, which frames) and
reduces (the probability and quantile maps); this package only schedules:
what runs where, how many CPUs each task gets, and what is retried.
"""

__version__ = "0.1.0"
