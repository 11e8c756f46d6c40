"""Nested (coarse-to-fine) static solve: follow the buckling path on a coarse network, carry its
equilibrium onto the fine network, finish there with Newton.

The biased continuation that picks the buckling branch is the expensive part of a static solve
and its cost grows with the resolution (more unknowns, a stiffer system, more Newton iterations
per step). A coarse network of the same layout follows the same path cheaply; its equilibrium
at full actuation, interpolated by rest arc length
(:func:`gridshell.mechanics.prolongation.prolongate`), is close to the fine one, and a single
Newton solve at ``lambda = 1`` without bias (as :func:`gridshell.solvers.static.solve_from_nearby`)
converges to it in a few iterations. The stability certificate and the escape from an unstable
equilibrium then run on the fine network as in the plain solve
(:func:`gridshell.simulation.simulate.simulate_network`).

The coarse continuation selects the branch. Where a design is multistable, the plain fine
continuation may take another branch than the coarse one; the result's ``selection`` names the
coarse solve that chose it. A coarse state that left a symmetric saddle keeps only part of the
mirrors; the fine Newton then works on the unknowns of that part (the full reduction would
project it back onto the saddle), so the fine state is the mirror image the coarse escape chose.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from gridshell.mechanics.network import RodNetwork
from gridshell.mechanics.prolongation import edges_per_cell, prolongate
from gridshell.mechanics.subsymmetry import invariant_part, same_mirrors, stabiliser
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.simulation.settings import SimulationSettings
from gridshell.solvers.dofmap import DofMap

if TYPE_CHECKING:
    from gridshell.simulation.simulate import SimulationResult

#: A coarse state farther than this from its mirror images (m) is asymmetric: one solved on a
#: symmetry reduction is symmetric to round-off, one that left a saddle (1 mm kick) is not.
ASYMMETRY_TOL = 1e-7


def coarse_settings(settings: SimulationSettings) -> SimulationSettings:
    """Settings of the coarse solve: the same protocol at ``coarse_nodes_per_cell``, plain (not
    nested), without the smallest-eigenvalue diagnostic."""
    if settings.coarse_nodes_per_cell is None:
        raise ValueError("the settings ask for no nested solve (coarse_nodes_per_cell is None)")
    return replace(
        settings,
        nodes_per_cell=settings.coarse_nodes_per_cell,
        coarse_nodes_per_cell=None,
        smallest_eigenvalue=False,
    )


def check_coarse(
    settings: SimulationSettings, coarse: SimulationResult | None, warm_start: bool
) -> None:
    """ValueError unless ``coarse`` fits the settings: a nested setting needs a coarse result at
    ``coarse_nodes_per_cell`` edges per cell (unless a ``warm_start`` of the same topology is
    used instead), and a coarse result needs that setting (so the recorded settings say what was
    done)."""
    wanted = settings.coarse_nodes_per_cell
    if coarse is None:
        if wanted is not None and not warm_start:
            raise ValueError(
                "coarse_nodes_per_cell needs the coarse solve: pass coarse=..., or call "
                "simulate(design, settings), which runs it"
            )
        return
    if settings.solver != "static":
        raise ValueError(f"a coarse result nests the static solver; solver={settings.solver!r}")
    found = edges_per_cell(coarse.network)
    if wanted is None or found != wanted:
        raise ValueError(
            f"coarse result has {found} edges per cell but the settings say "
            f"coarse_nodes_per_cell={wanted!r}"
        )


def nested_start(
    model, network: RodNetwork, coarse: SimulationResult, symmetry: str, group
) -> tuple[np.ndarray | None, str, str]:
    """Fine DOF vector at full actuation from the coarse equilibrium, the branch selection in
    words, and the symmetry note (:func:`fit_to_reduction` puts the model on the mirrors of
    ``group`` that the coarse state keeps). The DOF vector is None when the coarse solve did
    not converge (the model is then left as it was).

    Twist DOFs (full model) start at zero about the fine reference frames."""
    k, fine_k = edges_per_cell(coarse.network), edges_per_cell(network)
    if not coarse.converged:
        return None, f"coarse solve at {k} edges per cell failed ({coarse.reason})", symmetry
    positions, symmetry = fit_to_reduction(
        model, coarse.network, coarse.positions, symmetry, group, "coarse equilibrium"
    )
    q = np.zeros(model.n_dofs)
    q[: 3 * network.n_nodes] = prolongate(coarse.network, positions, network).ravel()
    selection = (
        f"branch of the coarse solve at {k} edges per cell ({coarse.selection}; "
        f"{coarse.iterations} Newton iterations), interpolated to {fine_k} edges per cell and "
        "finished by Newton at lambda = 1 without bias"
    )
    return model.with_prescribed(q, 1.0), selection, symmetry


def nested_snapshots(
    coarse: SimulationResult, network: RodNetwork, final: np.ndarray, wanted
) -> list[tuple[float, np.ndarray]]:
    """The buckling sequence of a nested solve on the fine ``network``: the coarse solve's
    snapshots before full actuation, interpolated (figures only: they are coarse equilibria),
    and the fine equilibrium ``final`` (m) at ``lambda = 1`` when ``wanted``."""
    out = [
        (float(s), prolongate(coarse.network, positions, network))
        for s, positions in coarse.snapshots
        if s < 1.0
    ]
    return out + ([(1.0, final.copy())] if 1.0 in [float(s) for s in wanted] else [])


def fit_to_reduction(
    model, network: RodNetwork, positions: np.ndarray, symmetry: str, group, what: str
) -> tuple[np.ndarray, str]:
    """A start state (m, on ``network``, which may be coarser than ``model.network``) for
    Newton on ``model``'s unknowns, and the symmetry note. With the mirror ``group`` of
    ``model.network`` (None: no reduction, the model and ``symmetry`` stay as they are), the
    state is symmetrised exactly onto the mirrors it keeps (all of them for a symmetric state;
    for one that left a saddle, the subgroup the escape kept) and the model is put on the
    unknowns of those mirrors: a reduction by mirrors the state breaks would project it back
    onto the saddle."""
    if group is None or len(network.spring_pairs):
        return positions, symmetry  # no reduction (none uses spring-joined node pairs)
    own = symmetry_group(network)
    kept = stabiliser(positions, own, ASYMMETRY_TOL)
    if len(kept) == len(own):
        model.use_dofmap(model.mirror_dofmap(group))
        return invariant_part(positions, own), model.dofs.description
    model_kept = same_mirrors(group, kept)
    model.use_dofmap(
        model.mirror_dofmap(model_kept) if len(model_kept) > 1 else DofMap.identity(model.free)
    )
    note = f"{model.dofs.description} ({what} keeps {len(kept)} of {len(own)} mirrors)"
    return invariant_part(positions, kept), note
