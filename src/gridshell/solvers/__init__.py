"""Equilibrium solvers: quasi-static continuation (default) and implicit-Euler dynamics, the
damped Newton method they share, the linear algebra and the stability certificate. They work
on any :class:`RodModel` and on the unknowns of its :class:`~gridshell.solvers.dofmap.DofMap`.

Importing the package keeps freed memory for reuse in this process
(:mod:`gridshell.solvers.memory`)."""

from gridshell.solvers.memory import keep_freed_memory
from gridshell.solvers.rod_model import RodModel

keep_freed_memory()

__all__ = ["RodModel"]
