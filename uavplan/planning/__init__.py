"""From a scenario to a path: the default pipeline, its solvers, the swarms."""
