"""``uavplan bench``: reproduce the paper's comparison (Tables 2-3, Figs. 1-5) and rank peers.

One module per job: :mod:`.runner` runs and caches every (case, algorithm,
seed), :mod:`.peers` wraps pyswarms and OMPL on the same scenarios and cost,
:mod:`.stats` aggregates and tests, :mod:`.report` writes the Markdown and
:mod:`.figures` the PNGs (matplotlib, the ``plot`` extra).
"""
