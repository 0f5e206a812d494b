"""Flight logs: reading the track a vehicle recorded and judging it against a scenario."""
