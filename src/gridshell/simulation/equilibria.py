"""Other stable equilibria of a design: re-run its buckling under other imperfections.

Buckling a flat grid is a bifurcation, and what breaks the flat state's symmetry picks the
equilibrium (by default the upward bias gravity). :func:`find_equilibria` re-runs the same
simulation with the bias reversed and off and with seeded smooth random loads and initial
shapes (:class:`~gridshell.simulation.simulate.Imperfection`), keeps the converged stable results
and groups them: two results are one equilibrium when their energies agree to ``energy_rtol`` and
no node is more than ``distance_tol`` apart. Equilibria that are mirror images of each other
(the network's mirrors, and z -> -z: the flat grid cannot tell up from down) are listed
separately and marked. Same arguments, same answer (seeded).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from gridshell.design.design import Design
from gridshell.mechanics.network import gridshell_network
from gridshell.mechanics.symmetry import symmetry_group
from gridshell.simulation.simulate import (
    Imperfection,
    SimulationResult,
    SimulationSettings,
    simulate_network,
)

DEFAULT_GRAVITY = 9.81  # m/s², bias magnitude of the trials when the settings have none
LOAD = 9.81  # m/s², largest acceleration of a random load trial
SHAPE_FRACTION = 0.01  # largest initial offset of a shape trial / footprint extent


@dataclass(frozen=True)
class Trial:
    """One re-run: a bias gravity (m/s², + up) and an optional imperfection."""

    label: str
    bias_gravity: float
    imperfection: Imperfection | None = None


def imperfection_trials(
    count: int, seed: int = 0, gravity: float = DEFAULT_GRAVITY, extent: float = 1.0
) -> list[Trial]:
    """Bias upward, downward and off, then ``count`` seeded random trials without bias,
    alternating a random load of up to ``LOAD`` m/s² ("load#i") and a random initial shape of up
    to ``SHAPE_FRACTION`` of ``extent`` (m, "shape#i"). Trial i's seed comes from (seed, i), so
    a longer list extends a shorter one."""
    if isinstance(count, bool) or int(count) != count or count < 0:
        raise ValueError(f"imperfection count must be an integer >= 0, got {count!r}")
    g = abs(gravity) or DEFAULT_GRAVITY
    trials = [Trial(f"bias +{g:g}", g), Trial(f"bias -{g:g}", -g), Trial("no bias", 0.0)]
    for i in range(1, int(count) + 1):
        s = int(np.random.SeedSequence([int(seed), i]).generate_state(1)[0])
        if i % 2:
            trials.append(Trial(f"load#{i}", 0.0, Imperfection(load=LOAD, seed=s)))
        else:
            trials.append(
                Trial(f"shape#{i}", 0.0, Imperfection(shape=SHAPE_FRACTION * extent, seed=s))
            )
    return trials


@dataclass(eq=False)
class Equilibrium:
    """A distinct stable equilibrium: energy (J), lowest node z_min (m, < 0 violates GC7),
    largest node distance to the default result (m), the trials that reached it and, if it is
    a mirror image of an earlier-listed equilibrium, that one's index and the mirror."""

    energy: float
    z_min: float
    distance: float
    positions: np.ndarray = field(repr=False)
    trials: list[str] = field(default_factory=list)
    mirror_of: int | None = None
    mirror: str = ""

    @property
    def count(self) -> int:
        return len(self.trials)


@dataclass
class EquilibriumSearch:
    """Outcome of :func:`find_equilibria`: the default result, the distinct stable equilibria
    (lowest energy first), which of them the default reached (None: it converged to none, or
    to an unstable state) and the trials that gave no stable equilibrium, with why."""

    default: SimulationResult
    equilibria: list[Equilibrium]
    default_index: int | None
    rejected: list[tuple[str, str]]
    legend: str = ""

    @property
    def multistable(self) -> bool:
        return len(self.equilibria) > 1

    def table(self) -> pd.DataFrame:
        """One row per equilibrium (index from 1; distances in mm)."""
        rows = []
        for i, eq in enumerate(self.equilibria):
            rows.append(
                {
                    "#": i + 1,
                    "energy [J]": eq.energy,
                    "z_min [m]": eq.z_min,
                    "max dist to default [mm]": 1e3 * eq.distance,
                    "trials": eq.count,
                    "default": "yes" if i == self.default_index else "",
                    "mirror of": (
                        f"#{eq.mirror_of + 1} ({eq.mirror})" if eq.mirror_of is not None else ""
                    ),
                    "reached by": "; ".join(eq.trials),
                }
            )
        return pd.DataFrame(rows)

    def summary(self) -> str:
        """Text for the command line: the table, which one the default is, rejected trials."""
        n = len(self.equilibria)
        which = (
            f"equilibrium #{self.default_index + 1} of {n}"
            if self.default_index is not None
            else "no stable equilibrium"
        )
        lines = [
            f"stable equilibria found: {n} "
            f"({sum(eq.count for eq in self.equilibria)} of "
            f"{sum(eq.count for eq in self.equilibria) + len(self.rejected)} trials)",
            self.table().to_string(index=False, float_format=lambda v: f"{v:.6g}")
            if n
            else "(none)",
            f"default result: {which}, selected by {self.default.selection}",
        ]
        lines += [f"no stable equilibrium: {label}: {why}" for label, why in self.rejected]
        if self.legend:
            lines.append(f"trials: {self.legend}")
        return "\n".join(lines)

    def records(self) -> list[dict]:
        """JSON-ready list of the equilibria (SI units), e.g. for a dataset attribute."""
        return [
            {
                "energy": eq.energy,
                "z_min": eq.z_min,
                "distance_to_default": eq.distance,
                "trials": eq.trials,
                "default": i == self.default_index,
                "mirror_of": None if eq.mirror_of is None else eq.mirror_of + 1,
            }
            for i, eq in enumerate(self.equilibria)
        ]


def total_energy(result: SimulationResult) -> float:
    """Elastic plus spring energy (J) of a result."""
    return float(sum(result.energies.values()))


def _same(a_energy, a_pos, b_energy, b_pos, energy_rtol, distance_tol) -> bool:
    gap = np.linalg.norm(a_pos - b_pos, axis=1).max() if len(a_pos) else 0.0
    return (
        abs(a_energy - b_energy) <= energy_rtol * max(abs(a_energy), abs(b_energy), 1e-12)
        and gap <= distance_tol
    )


def _mirrors(network) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, 3x3 matrix, node permutation) of the network's mirrors, each also combined with
    z -> -z, identity left out; perm[n] is the node at the mirror image of node n's rest
    position."""
    out = []
    for g, perm in symmetry_group(network):
        for m in (g, np.diag([1.0, 1.0, -1.0]) @ g):
            if not np.allclose(m, np.eye(3)):
                out.append((_mirror_name(m), m, perm))
    return out


def _mirror_name(m: np.ndarray) -> str:
    """A signed permutation matrix in words, e.g. "(x, y, z) -> (y, x, -z)"."""
    image = []
    for row in m:
        j = int(np.argmax(np.abs(row)))
        image.append(("-" if row[j] < 0 else "") + "xyz"[j])
    return f"(x, y, z) -> ({', '.join(image)})"


def _mirror_image(positions: np.ndarray, m: np.ndarray, perm: np.ndarray) -> np.ndarray:
    image = np.empty_like(positions)
    image[perm] = positions @ m.T
    return image


def find_equilibria_network(
    network,
    settings: SimulationSettings | None = None,
    target=None,
    imperfections: int = 4,
    seed: int = 0,
    energy_rtol: float = 1e-6,
    distance_tol: float = 1e-3,
) -> EquilibriumSearch:
    """Equilibria of a rod network (see the module docstring); ``distance_tol`` in m."""
    settings = settings or SimulationSettings()
    default = simulate_network(network, settings, target)
    extent = float(np.abs(network.rest_positions[:, :2]).max())
    trials = [
        t
        for t in imperfection_trials(imperfections, seed, settings.bias_gravity, extent)
        if t.imperfection is not None or t.bias_gravity != settings.bias_gravity
    ]
    mirrors = _mirrors(network)
    found: list[Equilibrium] = []
    rejected: list[tuple[str, str]] = []
    default_label = "default"
    runs = [(default_label, default)] + [
        (
            t.label,
            simulate_network(
                network,
                dataclasses.replace(settings, bias_gravity=t.bias_gravity),
                target,
                imperfection=t.imperfection,
            ),
        )
        for t in trials
    ]
    default_eq = None
    for label, result in runs:
        if not (result.converged and result.stability.stable):
            why = result.reason if not result.converged else "converged to an unstable state"
            rejected.append((label, why))
            continue
        energy = total_energy(result)
        match = next(
            (
                eq
                for eq in found
                if _same(
                    eq.energy, eq.positions, energy, result.positions, energy_rtol, distance_tol
                )
            ),
            None,
        )
        if match is None:
            match = Equilibrium(
                energy,
                result.z_min,
                float(np.linalg.norm(result.positions - default.positions, axis=1).max()),
                result.positions.copy(),
            )
            found.append(match)
        match.trials.append(label)
        if result is default:
            default_eq = match
    order = _ordered(found, energy_rtol)
    for i, eq in enumerate(order):
        _mark_mirror(eq, order[:i], mirrors, energy_rtol, distance_tol)
    return EquilibriumSearch(
        default,
        order,
        order.index(default_eq) if default_eq is not None else None,
        rejected,
        _legend(trials, seed),
    )


def _ordered(found: list[Equilibrium], energy_rtol: float) -> list[Equilibrium]:
    """Lowest energy first; equal energies (within ``energy_rtol``): GC7-satisfying first, then
    by distance to the default."""
    by_energy = sorted(found, key=lambda eq: eq.energy)
    level, levels = 0, []
    for k, eq in enumerate(by_energy):
        if k and eq.energy - by_energy[k - 1].energy > energy_rtol * abs(eq.energy):
            level += 1
        levels.append(level)
    keyed = sorted(
        zip(levels, by_energy, strict=True), key=lambda p: (p[0], p[1].z_min < -1e-9, p[1].distance)
    )
    return [eq for _, eq in keyed]


def _legend(trials: list[Trial], seed: int) -> str:
    """What the trial labels mean (bias in m/s², + up)."""
    parts = []
    loads = [t.imperfection for t in trials if t.imperfection is not None and t.imperfection.load]
    shapes = [t.imperfection for t in trials if t.imperfection is not None and t.imperfection.shape]
    if loads:
        parts.append(f"load#i = smooth random out-of-plane load up to {loads[0].load:g} m/s^2")
    if shapes:
        parts.append(
            f"shape#i = smooth random initial out-of-plane offset up to "
            f"{1e3 * shapes[0].shape:.3g} mm"
        )
    if parts:
        parts.append(f"no bias, seeds from (seed {seed}, i)")
    return "; ".join(["bias in m/s^2 (+ up)", *parts])


def _mark_mirror(
    eq: Equilibrium, found: list[Equilibrium], mirrors, energy_rtol, distance_tol
) -> None:
    """Mark ``eq`` as the mirror image of the first equilibrium in ``found`` it matches
    (mirror_of is an index into ``found``)."""
    for i, other in enumerate(found):
        for name, m, perm in mirrors:
            if _same(
                other.energy,
                _mirror_image(other.positions, m, perm),
                eq.energy,
                eq.positions,
                energy_rtol,
                distance_tol,
            ):
                eq.mirror_of, eq.mirror = i, name
                return


def find_equilibria(
    design: Design,
    settings: SimulationSettings | None = None,
    imperfections: int = 4,
    seed: int = 0,
    energy_rtol: float = 1e-6,
    distance_tol: float = 1e-3,
) -> EquilibriumSearch:
    """Distinct stable equilibria a design can buckle into.

    Parameters
    ----------
    design : Design
        The design whose flat grid is buckled.
    settings : SimulationSettings, optional
        The default run's settings; the trials vary only the branch-selecting bias and
        imperfections.
    imperfections : int
        Number of seeded random trials (smooth loads and initial offsets, taking turns) beside
        the default run and the runs with the bias reversed and off.
    seed : int
        Seed of the first random trial; the same ``imperfections`` and ``seed`` give the same
        answer, and a larger ``imperfections`` adds trials after the existing ones.
    energy_rtol, distance_tol : float
        Two results are one equilibrium when their energies agree to ``energy_rtol`` and no
        node is more than ``distance_tol`` (m) from its counterpart.

    Returns
    -------
    EquilibriumSearch
        The equilibria (energy in J, lowest node, distance to the default result, the trials
        that reached each, mirror relations) and which one the default run reached.
    """
    settings = settings or SimulationSettings()
    network = gridshell_network(
        design.layout, settings.nodes_per_cell, settings.min_end_fraction, settings.network_joint
    )
    return find_equilibria_network(
        network, settings, design.target, imperfections, seed, energy_rtol, distance_tol
    )
