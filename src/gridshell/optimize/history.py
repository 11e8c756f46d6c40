"""History of a design run as an ``xarray.Dataset``, rewritten atomically after every generation.

Variables (SI units; ``units`` and ``long_name`` on each):

- ``genes (generation, individual, gene)``: every chromosome asked by the optimiser;
- ``fitness (generation, individual)``: eq. (22), ``+inf`` for an infeasible design (netCDF
  stores inf exactly; no variable holds NaN);
- ``reason (generation, individual)``: ``"ok"`` or why the design is infeasible;
- ``population_size (generation)``: individuals in the generation. CMA-ES restarts enlarge the
  population, so the ``individual`` axis has the largest size seen; entries at
  ``individual >= population_size`` are padding (genes 0, fitness +inf, reason ``""``);
- ``best_fitness_so_far (generation)``, ``best_genes_so_far (generation, gene)``: the lowest
  fitness evaluated up to that generation (first one on ties; while nothing is feasible it is
  +inf with generation 0's first chromosome);
- ``n_simulations (generation)``, ``wall_time (generation)``: forward simulations and seconds
  since the start of the run, cumulative over resumed sessions;
- ``optimizer_state (state_byte)``: uint8 bytes of a pickle ``{"optimizer": opt.get_state(),
  "cache": evaluator.export_cache()}``. Keeping it inside the history file makes the records and
  the state one atomic write, so a killed run always resumes from a consistent pair.

Attributes: ``target_name``, ``target_kind``, ``rods``, ``optimizer``, ``seed``, ``settings`` (the
run configuration as canonical JSON, compared on resume) and its ``settings_sha256``,
``gridshell_version``, ``status`` (``"running"`` or ``"finished"``).

When the run finishes, :func:`final_variables` adds the chosen design (``final_genes``,
``final_fitness``), the optimiser's best and, with refinement, ``refined_*``/``refine_*``
variables; the re-simulated shape of the final design is a separate simulation dataset,
:func:`best_path` (``design.nc`` -> ``design_best.nc``).
"""

from __future__ import annotations

import hashlib
import pickle
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import xarray as xr

import gridshell
from gridshell.io import cf_variable, fitness_units, gene_units, read_dataset, write_dataset

STATE = "optimizer_state"


def best_path(path) -> Path:
    """File of the final design's simulation dataset: ``<stem>_best.nc`` beside ``path``."""
    path = Path(path)
    return path.with_name(f"{path.stem}_best.nc")


@dataclass(frozen=True)
class GenerationRecord:
    """One evaluated generation: chromosomes ``(k, d)``, fitness ``(k,)`` (+inf infeasible),
    reasons, and the cumulative simulations and wall time (s) after it."""

    genes: np.ndarray
    fitness: np.ndarray
    reasons: tuple[str, ...]
    n_simulations: int
    wall_time: float


class History:
    """Records of a run with ``gene_names`` for a target of ``target_kind``; ``config`` is the
    run configuration (JSON text), ``attrs`` the descriptive attributes, ``records`` those of
    generations already run (when resuming)."""

    def __init__(self, gene_names, target_kind: str, config: str, attrs: dict, records=()):
        self.gene_names = list(gene_names)
        self.target_kind = target_kind
        self.config = config
        self.attrs = dict(attrs)
        self.records: list[GenerationRecord] = list(records)

    def append(self, record: GenerationRecord) -> None:
        self.records.append(record)

    @property
    def generations(self) -> int:
        return len(self.records)

    def best(self) -> tuple[float, np.ndarray]:
        """Lowest fitness over all records and its chromosome (first on ties)."""
        f, g = self._best_so_far()
        return float(f[-1]), g[-1].copy()

    def _best_so_far(self) -> tuple[np.ndarray, np.ndarray]:
        best_f, best_g = np.inf, self.records[0].genes[0]
        fs, gs = [], []
        for r in self.records:
            i = int(np.argmin(r.fitness))
            if r.fitness[i] < best_f:
                best_f, best_g = float(r.fitness[i]), r.genes[i]
            fs.append(best_f)
            gs.append(best_g)
        return np.array(fs), np.array(gs)

    def dataset(self, state: bytes, final: dict | None = None) -> xr.Dataset:
        """The history dataset with the optimiser ``state`` and, at the end, ``final``
        variables (:func:`final_variables`)."""
        sizes = np.array([r.fitness.size for r in self.records], dtype=np.int64)
        k, d = int(sizes.max()), len(self.gene_names)
        genes = np.zeros((len(self.records), k, d))
        fitness = np.full((len(self.records), k), np.inf)
        reasons = np.full((len(self.records), k), "", dtype=object)
        for g, r in enumerate(self.records):
            genes[g, : r.fitness.size], fitness[g, : r.fitness.size] = r.genes, r.fitness
            reasons[g, : r.fitness.size] = r.reasons
        best_f, best_g = self._best_so_far()
        units = fitness_units(self.target_kind)
        gene_kw = {"gene_units": " ".join(gene_units(self.gene_names))}
        data = {
            "genes": cf_variable(
                ("generation", "individual", "gene"),
                genes,
                "mixed",
                "chromosome (radii R_* in m, angles theta_* in rad)",
                **gene_kw,
            ),
            "fitness": cf_variable(
                ("generation", "individual"),
                fitness,
                units,
                "fitness of eq. (22); +inf: infeasible design",
            ),
            "reason": cf_variable(
                ("generation", "individual"), reasons, "1", "'ok' or why the design is infeasible"
            ),
            "population_size": cf_variable(
                "generation",
                sizes,
                "1",
                "individuals in the generation (later entries along 'individual' are padding)",
            ),
            "best_fitness_so_far": cf_variable(
                "generation", best_f, units, "lowest fitness evaluated so far"
            ),
            "best_genes_so_far": cf_variable(
                ("generation", "gene"),
                best_g,
                "mixed",
                "chromosome of the lowest fitness so far",
                **gene_kw,
            ),
            "n_simulations": cf_variable(
                "generation",
                np.array([r.n_simulations for r in self.records], dtype=np.int64),
                "1",
                "forward simulations run since the start",
            ),
            "wall_time": cf_variable(
                "generation",
                np.array([r.wall_time for r in self.records]),
                "s",
                "wall-clock time since the start",
            ),
            STATE: cf_variable(
                "state_byte",
                np.frombuffer(state, dtype=np.uint8),
                "1",
                "pickled optimiser state and fitness cache (for resuming)",
            ),
            **(final or {}),
        }
        coords = {
            "generation": cf_variable(
                "generation",
                np.arange(len(self.records)),
                "1",
                "generation index (initial population = 0)",
            ),
            "gene": cf_variable("gene", self.gene_names, "1", "gene name (chromosome order)"),
        }
        return xr.Dataset(data, coords=coords, attrs=self._attrs(final is not None))

    def _attrs(self, finished: bool) -> dict:
        return {
            "Conventions": "CF-1.8",
            "title": f"gridshell design history: {self.attrs.get('target_name')}, "
            f"{self.attrs.get('rods')} rods, {self.attrs.get('optimizer')}",
            "history": f"{datetime.now(UTC).isoformat(timespec='seconds')} gridshell design",
            "gridshell_version": gridshell.__version__,
            **self.attrs,
            "settings": self.config,
            "settings_sha256": hashlib.sha256(self.config.encode()).hexdigest(),
            "status": "finished" if finished else "running",
        }

    def write(self, path, state: bytes, final: dict | None = None) -> Path:
        """Write the dataset atomically (see :func:`gridshell.io.netcdf.write_dataset`)."""
        return write_dataset(self.dataset(state, final), path)


def read_history(path) -> tuple[str, list[GenerationRecord], bytes]:
    """(configuration JSON, generation records, optimiser-state bytes) of a history file."""
    ds = read_dataset(path)
    if STATE not in ds or "settings" not in ds.attrs:
        raise ValueError(f"{path} is not a gridshell design history")
    records = []
    for g in range(ds.sizes["generation"]):
        k = int(ds.population_size[g])
        records.append(
            GenerationRecord(
                genes=ds.genes.values[g, :k].copy(),
                fitness=ds.fitness.values[g, :k].copy(),
                reasons=tuple(str(v) for v in ds.reason.values[g, :k]),
                n_simulations=int(ds.n_simulations[g]),
                wall_time=float(ds.wall_time[g]),
            )
        )
    return ds.attrs["settings"], records, ds[STATE].values.tobytes()


def pack_state(optimizer_state: dict, cache: dict) -> bytes:
    """Bytes stored in ``optimizer_state``."""
    return pickle.dumps({"optimizer": optimizer_state, "cache": cache})


def unpack_state(state: bytes) -> tuple[dict, dict]:
    """(optimiser state, evaluator cache) from :func:`pack_state` bytes."""
    data = pickle.loads(state)
    return data["optimizer"], data["cache"]


def final_variables(
    gene_names,
    target_kind: str,
    genes,
    fitness: float,
    reason: str,
    optimizer_genes,
    optimizer_fitness: float,
    n_simulations: int,
    refinement=None,
    certification=None,
    local_start=None,
) -> dict:
    """Variables describing the end of a run (``refinement``: a
    :class:`~gridshell.optimize.refine.RefineOutcome` or None; ``certification``: a
    :class:`~gridshell.optimize.certify.CertifyOutcome` or None; ``local_start``: a
    :class:`~gridshell.optimize.local.LocalStart` or None)."""
    units = fitness_units(target_kind)
    gene_kw = {"gene_units": " ".join(gene_units(gene_names))}
    out = {
        "final_genes": cf_variable(
            "gene",
            np.asarray(genes, dtype=float),
            "mixed",
            "chromosome of the final design",
            **gene_kw,
        ),
        "final_fitness": cf_variable(
            (), float(fitness), units, "eq. (22) of the final design", reason=reason
        ),
        "optimizer_best_genes": cf_variable(
            "gene",
            np.asarray(optimizer_genes, dtype=float),
            "mixed",
            "best chromosome found by the optimiser",
            **gene_kw,
        ),
        "optimizer_best_fitness": cf_variable(
            (), float(optimizer_fitness), units, "eq. (22) of the optimiser's best design"
        ),
        "total_simulations": cf_variable(
            (),
            np.int64(n_simulations),
            "1",
            "forward simulations of the whole run, refinement and final re-simulation included",
        ),
    }
    if refinement is not None:
        r = refinement
        out |= {
            "refined_genes": cf_variable(
                "gene",
                r.candidate_genes,
                "mixed",
                "chromosome proposed by the refinement",
                **gene_kw,
            ),
            "refined_fitness": cf_variable(
                (),
                r.candidate_fitness,
                units,
                "eq. (22) of the proposed chromosome, simulated from scratch (+inf: infeasible)",
                reason=r.candidate_reason,
            ),
            "refine_accepted": cf_variable(
                (),
                np.int8(r.accepted),
                "1",
                "refinement accepted",
                flag_values=np.array([0, 1], dtype=np.int8),
                flag_meanings="false true",
            ),
            "refine_simulations": cf_variable(
                (), np.int64(r.n_simulations), "1", "forward simulations of the refinement"
            ),
            "refine_cost_start": cf_variable(
                (), r.cost_start, "m3", "least-squares cost at the start"
            ),
            "refine_cost_end": cf_variable(
                (), r.cost_end, "m3", "least-squares cost at the end", message=r.message
            ),
        }
    if certification is not None:
        out |= _certification_variables(certification, units, gene_kw)
    if local_start is not None:
        out |= _local_start_variables(local_start, units, gene_kw)
    return out


def _local_start_variables(s, units: str, gene_kw: dict) -> dict:
    """The design the search started from after SLSQP at the search resolution, and its cost."""
    return {
        "local_start_genes": cf_variable(
            "gene", s.genes, "mixed", "chromosome the search started from", **gene_kw
        ),
        "local_start_fitness": cf_variable(
            (), s.fitness, units, "eq. (22) of the local start (+inf: invalid)", reason=s.reason
        ),
        "local_start_simulations": cf_variable(
            (), np.int64(s.n_simulations), "1", "forward simulations of the local start"
        ),
        "local_start_time": cf_variable(
            (), float(s.simulation_time), "s", "wall time of the local start"
        ),
    }


def _certification_variables(c, units: str, gene_kw: dict) -> dict:
    """Every evaluation of the certification at the reference resolution, and its cost."""
    dims = ("certify_evaluation", "gene")
    return {
        "certify_genes": cf_variable(
            dims, c.evaluated_genes, "mixed", "chromosome simulated at the reference", **gene_kw
        ),
        "certify_fitness": cf_variable(
            "certify_evaluation",
            c.evaluated_fitness,
            units,
            "eq. (22) at the reference resolution (+inf: infeasible there)",
        ),
        "certify_reason": cf_variable(
            "certify_evaluation",
            np.array(c.evaluated_reasons, dtype=str),
            "1",
            "verdict at the reference resolution",
        ),
        "certify_candidates": cf_variable(
            (), np.int64(c.n_candidates), "1", "leading evaluations that were search designs"
        ),
        "certify_nodes_per_cell": cf_variable(
            (), np.int64(c.nodes_per_cell), "1", "edges per grid cell of the reference"
        ),
        "certify_simulations": cf_variable(
            (), np.int64(c.n_simulations), "1", "forward simulations of the certification"
        ),
        "certify_time": cf_variable(
            (), float(c.simulation_time), "s", "wall time of the certification"
        ),
    }
