"""The Monte Carlo simulator: terrain sampling, traversal engine, contact checks
(the only place pymunk is imported), side-view physics and the mission executor."""
