"""Forward simulation of a design: settings, the solve, equilibria search, shape comparison."""
