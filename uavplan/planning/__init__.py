"""Planning: routes, the swarm, the lattice and the proofs that no path exists."""
