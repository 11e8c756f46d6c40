"""Forward simulation of a design: flat grid -> buckled gridshell, with its diagnostics.

``simulate(design, settings)`` builds the rod network (crossings as shared nodes, the mapping
method, or as spring-joined node pairs, see ``SimulationSettings.joint``), picks the model
(centreline when the scene allows, see :mod:`gridshell.mechanics.centreline`), runs the chosen
solver and measures the result: strains, energy split, fitness (eq. 22 and node-to-surface
distances), GC7 and a stability certificate of the final equilibrium. A failed solve is a clean
result with ``converged = False`` and its reason; positions are never NaN. ``result.selection``
says what picked the buckling branch (bias, an optional seeded :class:`Imperfection`, a saddle
left, or a coarse solve the result was finished from: ``SimulationSettings.coarse_nodes_per_cell``,
:mod:`gridshell.simulation.nested`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from gridshell.design.constraints import check_gc7
from gridshell.mechanics.centreline import CentrelineModel
from gridshell.mechanics.joints import SpringJoints
from gridshell.mechanics.network import RodNetwork, gridshell_network
from gridshell.mechanics.section import Section
from gridshell.mechanics.stresses import RodStresses, rod_stresses
from gridshell.simulation.branch import apply_imperfection, branch_selection
from gridshell.simulation.nested import (
    check_coarse,
    coarse_settings,
    fit_to_reduction,
    nested_snapshots,
    nested_start,
)
from gridshell.simulation.saddle import leave_unstable, reduce_by_symmetry
from gridshell.simulation.settings import Imperfection, SimulationSettings
from gridshell.simulation.shape_fit import ShapeFit, shape_fit
from gridshell.solvers.assembly import DofAssembler
from gridshell.solvers.dofmap import DofMap
from gridshell.solvers.dynamic import solve_dynamic
from gridshell.solvers.linalg import single_threaded_blas
from gridshell.solvers.newton import NewtonSettings
from gridshell.solvers.stability import NOT_AN_EQUILIBRIUM, StabilityCertificate, certify
from gridshell.solvers.static import solve_from_nearby, solve_static

if TYPE_CHECKING:
    from gridshell.design.design import Design
    from gridshell.surfaces import Target


@dataclass
class SimulationResult:
    """Outcome of one forward simulation (SI units)."""

    network: RodNetwork
    model: str
    model_reason: str
    positions: np.ndarray
    converged: bool
    iterations: int
    residual: float
    reason: str
    steps: int
    strain: np.ndarray
    energies: dict
    stability: StabilityCertificate
    gc7_ok: bool
    z_min: float
    fit: ShapeFit | None  # how well the shape fits its target; None without a target
    wall_time: float
    n_dofs: int
    n_free: int
    force_tol: float
    symmetry: str = "none"
    snapshots: list = field(default_factory=list)
    joint: str = "shared"
    joint_gap: float = 0.0  # largest distance between spring-joined nodes, m
    selection: str = ""  # what selected the buckling branch, in words
    coarse: SimulationResult | None = None  # the coarse solve a nested solve started from
    stresses: RodStresses | None = None  # stresses and utilisation of the final state

    @property
    def max_strain(self) -> float:
        return float(np.max(np.abs(self.strain))) if self.strain.size else 0.0


def choose_model(model: str, section: Section) -> tuple[str, str]:
    """Resolve ``model='auto'`` and say why."""
    if model == "auto":
        if section.isotropic:
            return "centreline", (
                "auto: isotropic section, straight rods, moment-free joints "
                "and ends -> zero equilibrium twist, centreline model exact"
            )
        return "full", (
            f"auto: {section.shape if section.shape == 'rectangle' else 'elliptic'} section: "
            "bending stiffness and fibre stress depend on the direction, so the material frame "
            "and twist DOFs are needed -> full model"
        )
    if model == "centreline" and not section.isotropic:
        raise ValueError(
            f"model 'centreline' needs an isotropic (round) section, got a {section.shape}; "
            "use 'full' or 'auto'"
        )
    return model, f"requested: {model}"


def build_model(
    name: str, network: RodNetwork, section: Section, springs: SpringJoints | None = None
):
    if name == "full":
        from gridshell.mechanics.full import FullModel

        return FullModel(network, section, springs)
    return CentrelineModel(network, section, springs)


def spring_joints(network: RodNetwork, settings: SimulationSettings) -> SpringJoints | None:
    """The network's spring joints for ``settings`` (None for shared nodes); ValueError when the
    network does not match the joint method."""
    if (settings.joint == "shared") != (len(network.spring_pairs) == 0):
        raise ValueError(
            f"joint {settings.joint!r} needs a network built with "
            f"gridshell_network(..., joint={settings.network_joint!r})"
        )
    if settings.joint == "shared":
        return None
    return SpringJoints(network, settings.spring_stiffness * min(settings.section.EI))


def force_tolerance(network: RodNetwork, section: Section, rtol: float) -> float:
    """Newton force tolerance (N): ``rtol * EI / L²`` with L the mean rod length."""
    mean_length = network.rest_lengths.sum() / max(len(network.rods), 1)
    return rtol * min(section.EI) / mean_length**2


@single_threaded_blas
def simulate_network(
    network: RodNetwork,
    settings: SimulationSettings,
    target: Target | None = None,
    warm_start: SimulationResult | None = None,
    imperfection: Imperfection | None = None,
    coarse: SimulationResult | None = None,
) -> SimulationResult:
    """Buckle a rod network from its flat state onto its final boundary.

    Parameters
    ----------
    network : RodNetwork
        Nodes, rods and prescribed ends (footprint and final positions, m).
    settings : SimulationSettings
        Solver, model, joints, tolerances and bias.
    target : Target, optional
        Scores the final shape (eq. 22 and node-to-surface distances); without it
        ``result.fit`` is None.
    warm_start : SimulationResult, optional
        The result of a nearby design with the same network topology (same node and edge
        count). The static solver then re-equilibrates from its shape in one Newton solve,
        which keeps the new design on the same buckling branch; if topologies differ or that
        solve fails, the full protocol runs.
    imperfection : Imperfection, optional
        An extra seeded load or initial shape that selects another buckling branch.
    coarse : SimulationResult, optional
        A solve of the same layout at ``settings.coarse_nodes_per_cell`` edges per cell (needed
        when that is set, unless the warm start is used): its equilibrium, interpolated onto
        ``network``, starts one Newton solve at full actuation without bias. If that fails (or
        the coarse solve did), the plain continuation runs and ``selection`` says so.

    Returns
    -------
    SimulationResult
        Always returned, also when the solve fails: then ``converged`` is False, ``reason``
        says why and the positions are the last accepted state (never NaN).
    """
    start = time.perf_counter()
    warm = warm_start is not None and _same_topology(warm_start.network, network)
    check_coarse(settings, coarse, warm)
    name, why = choose_model(settings.model, settings.section)
    joints = spring_joints(network, settings)
    implicit = joints if settings.joint == "spring-implicit" else None
    model = build_model(name, network, settings.section, implicit)
    newton = NewtonSettings(
        force_tol=force_tolerance(network, settings.section, settings.force_rtol),
        max_iterations=settings.max_iterations,
    )
    sec = settings.section
    bias = model.body_force(np.array([0.0, 0.0, sec.density * sec.area * settings.bias_gravity]))
    q0 = model.with_prescribed(
        np.concatenate(
            [network.rest_positions.ravel(), np.zeros(model.n_dofs - 3 * network.n_nodes)]
        ),
        0.0,
    )
    static_settings = settings.static
    if imperfection is not None:
        bias, q0, static_settings = apply_imperfection(
            model, network, settings, imperfection, bias, q0
        )
    selection = branch_selection(settings, imperfection, static_settings)
    broken = imperfection is not None and bool(imperfection.load or imperfection.shape)
    outcome, q_near, near = None, None, ""
    warm = warm and settings.solver == "static"
    # a start from a nearby state reduces by the mirrors that state keeps (fit_to_reduction)
    nearby = warm or (coarse is not None and coarse.converged)
    reduction, group = reduce_by_symmetry(model, network, settings, broken, apply=not nearby)
    if warm:
        positions, reduction = fit_to_reduction(
            model, warm_start.network, warm_start.positions, reduction, group, "warm start"
        )
        q_near = q0.copy()
        q_near[: 3 * network.n_nodes] = positions.ravel()
        near = "warm start from a nearby design's equilibrium (keeps its branch)"
    elif coarse is not None:
        q_near, near, reduction = nested_start(model, network, coarse, reduction, group)
    if q_near is not None:
        outcome = solve_from_nearby(model, q_near, newton)
        if outcome.converged:
            selection = near
            if not warm:
                outcome.snapshots = nested_snapshots(
                    coarse, network, model.positions(outcome.q), settings.snapshots
                )
        else:  # fall back to the full protocol
            start_from = "the warm start" if warm else "the coarse equilibrium"
            selection += f"; Newton from {start_from} failed ({outcome.reason}): plain continuation"
            model, outcome = build_model(name, network, settings.section, implicit), None
            reduction, group = reduce_by_symmetry(model, network, settings, broken)
    elif near:  # the coarse solve failed
        selection += f"; {near}: plain continuation"
    if outcome is None:
        solver = solve_static if settings.solver == "static" else solve_dynamic
        if settings.joint == "spring-explicit":
            solver = partial(solve_dynamic, explicit=joints)
        solver_settings = static_settings if settings.solver == "static" else settings.dynamic
        outcome = solver(model, q0, bias, solver_settings, newton, settings.snapshots)
    q = outcome.q
    hessian = _system_hessian(model, joints, q) if outcome.converged else None
    stability = (
        certify(hessian, settings.smallest_eigenvalue) if outcome.converged else NOT_AN_EQUILIBRIUM
    )
    if settings.solver == "static" and outcome.converged and not stability.stable:
        outcome, stability, note = leave_unstable(  # static: no explicit springs in hessian
            model, outcome, stability, settings, newton, group, hessian
        )
        reduction += note
        if "left it" in note:
            selection += "; then left an unstable equilibrium along negative curvature (1 mm kick)"
        q = outcome.q
    if outcome.converged and not stability.stable:
        selection += "; ended on an unstable equilibrium"
    positions = model.positions(q).copy()
    gc7_ok, z_min = check_gc7(positions)
    fit = shape_fit(positions, target, network) if target is not None else None
    strain = model.axial_strain(q)
    return SimulationResult(
        network=network,
        model=name,
        model_reason=why,
        positions=positions,
        converged=outcome.converged,
        iterations=outcome.iterations,
        residual=outcome.residual,
        reason=outcome.reason,
        steps=outcome.steps,
        strain=strain,
        energies=_energies(model, joints, q),
        stability=stability,
        gc7_ok=gc7_ok,
        z_min=z_min,
        fit=fit,
        wall_time=time.perf_counter() - start,
        n_dofs=model.n_dofs,
        n_free=len(model.free),
        force_tol=newton.force_tol,
        symmetry=reduction,
        snapshots=outcome.snapshots,
        joint=settings.joint,
        joint_gap=float(joints.gaps(q).max(initial=0.0)) if joints is not None else 0.0,
        selection=selection,
        coarse=coarse,
        stresses=rod_stresses(network, settings.section, strain, *model.curvatures(q)),
    )


def _system_hessian(model, joints: SpringJoints | None, q: np.ndarray):
    """Free-DOF Hessian of rods and springs at ``q``; explicit springs are not in the model, so
    their Hessian is added here: the stability certificate is for the coupled structure."""
    if joints is None or model.springs is not None:
        return model.free_system(q)
    hessian = model.free_hessian(q)
    _, _, blocks = joints.evaluate(q, True)
    return hessian + DofAssembler(
        model.n_dofs, DofMap.identity(model.free), [joints.pair_dofs]
    ).hessian([blocks])


def _energies(model, joints: SpringJoints | None, q: np.ndarray) -> dict[str, float]:
    """Energy split (J): the model's elastic parts plus the spring joints (zero without)."""
    spring = joints.evaluate(q, False)[0] if joints is not None else 0.0
    return {**model.energies(q), "spring": float(spring)}


def simulate(
    design: Design,
    settings: SimulationSettings | None = None,
    warm_start: SimulationResult | None = None,
    imperfection: Imperfection | None = None,
    coarse: SimulationResult | None = None,
) -> SimulationResult:
    """Forward simulation of a design: its flat grid buckled onto the final boundary.

    Parameters
    ----------
    design : Design
        Target, rod count and chromosome; its layout gives the rods and their ends.
    settings : SimulationSettings, optional
        Defaults to ``SimulationSettings()`` (static solver, centreline model where exact,
        4 edges per grid cell).
    warm_start, imperfection
        See :func:`simulate_network`.
    coarse : SimulationResult, optional
        The design's solve at ``settings.coarse_nodes_per_cell``; without it (and without a
        usable warm start) a nested setting runs that solve here (without a target: its
        ``fit`` is None), and ``wall_time`` includes it.

    Returns
    -------
    SimulationResult
        Positions (m), strains, energies (J), stability certificate, GC7, the fit to the
        design's target, and a status with its reason.
    """
    settings = settings or SimulationSettings()
    network = gridshell_network(
        design.layout, settings.nodes_per_cell, settings.min_end_fraction, settings.network_joint
    )
    warm = warm_start is not None and _same_topology(warm_start.network, network)
    own = coarse is None and not warm and settings.coarse_nodes_per_cell is not None
    if own:  # it only selects the branch: no target, no fit
        at = coarse_settings(settings)
        coarse_network = gridshell_network(
            design.layout, at.nodes_per_cell, at.min_end_fraction, at.network_joint
        )
        coarse = simulate_network(coarse_network, at, imperfection=imperfection)
    result = simulate_network(network, settings, design.target, warm_start, imperfection, coarse)
    result.wall_time += coarse.wall_time if own else 0.0
    return result


def _same_topology(a: RodNetwork, b: RodNetwork) -> bool:
    return (
        a.n_nodes == b.n_nodes
        and a.edges.shape == b.edges.shape
        and bool(np.array_equal(a.edges, b.edges))
    )
