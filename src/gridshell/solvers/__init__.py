"""Equilibrium solvers: quasi-static continuation (default) and implicit-Euler dynamics, the
damped Newton method they share, the linear algebra and the stability certificate. They work
on any :class:`RodModel` and on the unknowns of its :class:`~gridshell.solvers.dofmap.DofMap`."""

from gridshell.solvers.rod_model import RodModel

__all__ = ["RodModel"]
