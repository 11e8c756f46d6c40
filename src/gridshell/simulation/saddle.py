"""Mirror symmetry in a static solve: the reduction it starts on, and the way off a symmetric
saddle.

The static continuation runs on the unknowns of the network's mirror symmetry
(:mod:`gridshell.mechanics.symmetry`) where the scene allows it. Big grids can end there on a
symmetric saddle: :func:`leave_unstable` then follows the most unstable mode onto the mirrors
it keeps (:mod:`gridshell.mechanics.subsymmetry`) and certifies the state it reaches on all
free DOFs.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.subsymmetry import canonical_image, most_symmetric_descent, subgroups
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.simulation.settings import SimulationSettings
from gridshell.solvers.dofmap import DofMap
from gridshell.solvers.linalg import lowest_mode
from gridshell.solvers.newton import NewtonSettings
from gridshell.solvers.stability import certify
from gridshell.solvers.static import solve_from_nearby


def reduce_by_symmetry(
    model,
    network: RodNetwork,
    settings: SimulationSettings,
    broken: bool = False,
    apply: bool = True,
) -> tuple[str, list | None]:
    """Solve on mirror-image representatives when allowed (not when an imperfection has
    ``broken`` the symmetry); returns what was done, in words, and the mirror group used (None
    when none). ``apply=False`` only finds the group, for a caller that puts the model on the
    mirrors its start state keeps (:func:`gridshell.simulation.nested.fit_to_reduction`): the
    reduction by the whole group would be built for nothing where that state keeps fewer."""
    if settings.symmetry == "none" or settings.solver != "static":
        return "none", None
    if broken:
        return "none (an imperfection breaks the mirror symmetry)", None
    if settings.joint != "shared":  # mirrors are found by rest position: pairs coincide
        return "none (spring joints: coincident node pairs)", None
    if len(model.gauge_edges):
        return (
            "none (round section in the full model: its twist gauge is not mirror invariant)",
            None,
        )
    group = symmetry_group(network)
    if len(group) == 1:
        return "none (no mirror symmetry)", None
    if not apply:
        return f"{len(group)}-fold mirror symmetry", group
    model.use_dofmap(model.mirror_dofmap(group))
    return model.dofs.description, group


def leave_unstable(
    model,
    outcome,
    stability,
    settings: SimulationSettings,
    newton: NewtonSettings,
    group,
    hessian=None,
):
    """From an unstable equilibrium (a saddle, e.g. a symmetric state that prefers to break
    symmetry), kick 1 mm along its most unstable mode (the eigenvector of the smallest
    eigenvalue of the free-DOF Hessian, the mode a dynamic perturbation grows fastest along) and
    re-solve with the saddle-escaping Newton step; keep the result only if it is stable.

    With a mirror ``group`` (the reduction the solve used), the kick is the part of the mode
    that the largest possible subgroup keeps (the whole mode, for a non-degenerate one), and
    the re-solve works on that subgroup's unknowns: by symmetric criticality its equilibria are
    equilibria on all free DOFs, and the certificate is still taken on all of them. A state that
    is unstable again is left the same way, at most once per subgroup level.

    The full model leaves on all free DOFs, as its solve on all free DOFs does: where the
    unstable mode is degenerate (a pair of mirror-image modes), a subgroup's kick would pick
    another stable state than the solve without the reduction, and its state is not mapped to a
    canonical image (its reference frames would have to be mirrored too).

    ``hessian``: the free-DOF system (:meth:`free_system`) at ``outcome.q`` when the caller
    has it (the one its certificate factorised), so it is not assembled again.

    Returns (outcome, stability, note for the result)."""
    if model.n_dofs != model.n_position_dofs:
        group = None
    mirrors = group = group or [(np.eye(3), np.arange(model.network.n_nodes))]
    current = outcome
    for _ in range(len(subgroups(group))):
        model.use_dofmap(DofMap.identity(model.free))
        hessian = model.free_system(current.q) if hessian is None else hessian
        mode = lowest_mode(hessian)
        if mode is None:
            break
        field, kept = _symmetric_kick(model, hessian, mode[1], group)
        kick = current.q.copy()
        kick[: field.size] += 1e-3 * field.ravel() / np.abs(field).max()
        if len(kept) > 1:
            model.use_dofmap(model.mirror_dofmap(kept))
        escape = replace(newton, escape_saddles=True, max_iterations=4 * newton.max_iterations)
        left = solve_from_nearby(model, kick, escape)
        if not left.converged:
            break
        left.iterations += current.iterations
        current = left
        hessian = model.free_system(left.q)  # certified here, and the next saddle's if unstable
        left_stability = certify(hessian, settings.smallest_eigenvalue)
        if left_stability.stable:
            n = 3 * model.network.n_nodes
            left.q[:n] = canonical_image(
                model.positions(left.q), mirrors, model.network.node_lengths()
            ).ravel()
            model.commit(left.q)
            left.snapshots = [  # the path up to the saddle, then the state it led to
                *((t, x) for t, x in outcome.snapshots if t < 1.0),
                *((t, model.positions(left.q).copy()) for t, _ in outcome.snapshots if t >= 1.0),
            ]
            left.reason += " (after leaving an unstable equilibrium along negative curvature)"
            where = "all free DOFs" if len(kept) == 1 else model.dofs.description
            return left, left_stability, f"; first equilibrium unstable, left it on {where}"
        group = kept
    model.commit(outcome.q)
    return outcome, stability, "; equilibrium unstable, no stable state found next to it"


def _symmetric_kick(model, hessian, direction: np.ndarray, group):
    """(node field of the kick, the subgroup it keeps) from a free-DOF direction of negative
    curvature (:func:`gridshell.mechanics.subsymmetry.most_symmetric_descent`)."""
    free = model.free

    def to_field(v):
        full = np.zeros(model.n_dofs)
        full[free] = v
        return full[: model.n_position_dofs].reshape(-1, 3)

    def curvature(field):
        v = field.ravel()[free]
        return float(v @ (hessian @ v))

    if model.n_dofs != model.n_position_dofs:  # twist DOFs: on all free DOFs
        return to_field(direction), group[:1]
    return most_symmetric_descent(to_field(direction), curvature, group)
