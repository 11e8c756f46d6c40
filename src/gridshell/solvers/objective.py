"""Merit functions minimised by Newton: total potential energy and the implicit-Euler step."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from gridshell.solvers.rod_model import RodModel


@dataclass
class Inertia:
    """Implicit-Euler terms (eq. 14): lumped ``mass`` (per DOF), time step ``dt`` (s), predicted
    state ``q_pred = q_n + dt v_n``, previous state ``q_prev`` and mass-proportional viscous
    ``damping`` (1/s)."""

    mass: np.ndarray
    dt: float
    q_pred: np.ndarray
    q_prev: np.ndarray
    damping: float = 0.0


class Potential:
    """Merit on the unknowns of ``model.dofs``: elastic energy - f_ext . q (+ inertia terms).

    ``q_full`` supplies the prescribed DOFs; ``force`` is the external generalised force (N).
    Its gradient is the residual of the equilibrium (or of eq. 14 with inertia).
    Its Hessian comes in the storage Newton factorises fastest (:meth:`DofAssembler.system`),
    as a function that assembles it (Newton does not need every Hessian it could ask for).
    """

    def __init__(
        self,
        model: RodModel,
        q_full: np.ndarray,
        force: np.ndarray | None = None,
        inertia: Inertia | None = None,
    ):
        self.model = model
        self.q_full = q_full
        self.force = force  # None: no external force (skips its two full-length operations)
        self.inertia = inertia
        self.diagonal = None
        if inertia is not None:
            self.diagonal = inertia.mass * (1.0 / inertia.dt**2 + inertia.damping / inertia.dt)

    def full(self, r: np.ndarray) -> np.ndarray:
        """Full DOF vector of the solver's unknowns ``r``."""
        return self.model.dofs.expand(r, self.q_full)

    def start(self) -> np.ndarray:
        """The unknowns of ``q_full``."""
        return self.model.dofs.restrict(self.q_full)

    def __call__(self, r: np.ndarray, want_hessian: bool):
        q = self.full(r)
        energy, grad, blocks, assembler = self.model.solver_evaluate(q, want_hessian)
        phi = energy
        if self.force is not None:
            phi = energy - self.force @ q
            grad = grad - self.force
        if self.inertia is not None:
            m, dt = self.inertia.mass, self.inertia.dt
            dq = q - self.inertia.q_pred
            step = q - self.inertia.q_prev
            c = self.inertia.damping
            phi += 0.5 / dt**2 * (m @ dq**2) + 0.5 * c / dt * (m @ step**2)
            grad = grad + m * dq / dt**2 + c * m * step / dt
        # assembled when Newton asks: not after a chord step or at the converged point
        hessian = partial(assembler.system, blocks, self.diagonal) if want_hessian else None
        return phi, self.model.dofs.reduce(grad), hessian
