"""Measured numbers in the documentation come from generated tables, and only from them.

A generator (the Snakemake study, ``gridshell simulate --paper-table2``, a benchmark) writes a
Markdown table, or a dataset rendered here with the library's own table function. ``snapshot``
copies it into ``docs/tables/<name>.md`` with a provenance line: the command that made it, the
commit of the tree it ran in (and whether that tree was clean) and when the source was written.
README.md and docs/*.md show a snapshot between two markers::

    <!-- table: summary -->
    ... (rewritten by ``update``, compared by ``check``) ...
    <!-- end table -->

``<!-- table: forward; columns: solver | model | median_ms -->`` shows only those columns.
``update`` rewrites every marked block from its snapshot; ``check`` lists blocks that differ
from their snapshot or name a missing one (the test suite runs it).

    python -m gridshell.reporting.docs_tables snapshot /tmp/run [--names summary ...]
    python -m gridshell.reporting.docs_tables update
    python -m gridshell.reporting.docs_tables check
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
TABLES = Path("docs/tables")
INDEX = "README.md"
BLOCK = re.compile(
    r"^(?P<open><!-- table: (?P<spec>[^>]*?) -->\n)(?P<body>.*?)^(?P<close><!-- end table -->)$",
    re.DOTALL | re.MULTILINE,
)
MARKER = re.compile(r"^<!-- table:", re.MULTILINE)
STUDY = "snakemake -c2 (config/config.yaml)"


@dataclass(frozen=True)
class Source:
    """Where a generated table lives in a run directory, the command that writes it, and how
    to turn it into Markdown (None: the file is Markdown already)."""

    path: str
    command: str
    render: Callable[[Path], str] | None = None


def _solver_study(path: Path) -> str:
    import xarray as xr

    from gridshell.studies.joint_methods import study_table

    return study_table(xr.load_dataset(path)).to_markdown(index=False, floatfmt=".4g")


def _accuracy_cost(path: Path) -> str:
    """Cost of the default static solve against rod count, with the fitted exponents."""
    import pandas as pd
    import xarray as xr

    ds = xr.load_dataset(path)
    table = pd.DataFrame(
        {
            "rods": ds.rods.values,
            "free DOFs": ds.scaling_free_dofs.values,
            "unknowns (symmetry)": ds.scaling_unknowns.values,
            "wall [ms]": 1e3 * ds.scaling_wall_time.values,
            "CPU [ms]": 1e3 * ds.scaling_cpu_time.values,
        }
    )
    return table.to_markdown(index=False, floatfmt=".4g")


def _accuracy_exponents(path: Path) -> str:
    """Power laws fitted to the cost against rod count (least squares on logs)."""
    import pandas as pd
    import xarray as xr

    ds = xr.load_dataset(path)
    return pd.DataFrame(
        {
            "fit": ["wall time ∝ free DOFs^p", "CPU time ∝ free DOFs^p", "wall time ∝ rods^p"],
            "p": [
                float(ds.exponent_time_vs_dofs),
                float(ds.exponent_cpu_time_vs_dofs),
                float(ds.exponent_time_vs_rods),
            ],
        }
    ).to_markdown(index=False, floatfmt=".3g")


def _accuracy_reference(path: Path) -> str:
    """The accuracy study's reference: its own error (a second solve at a coarser K), its
    strain, and whether the target decides the choice (rankable)."""
    import pandas as pd
    import xarray as xr

    ds = xr.load_dataset(path)
    return pd.DataFrame(
        {
            "target": ds.target.values,
            "rankable": ds.rankable.values.astype(bool),
            "reference max strain": ds.reference_max_strain.values,
            "self-check max dist [mm]": 1e3 * ds.reference_check_distance.values,
            "self-check fitness err [%]": 1e2 * ds.reference_check_fitness_rel.values,
        }
    ).to_markdown(index=False, floatfmt=".4g")


def _initial_guesses(path: Path) -> str:
    """The area-based initial designs (eqs. 19-20) of the study at search fidelity."""
    import pandas as pd
    import xarray as xr

    rows = []
    for nc in sorted(path.glob("*.nc")):
        ds = xr.load_dataset(nc)
        rows.append(
            {
                "target": ds.attrs["target_name"],
                "rods": 2 * int(ds.attrs["rods_per_direction"]),
                "converged": bool(ds.converged),
                "stable": bool(ds.stable),
                "max strain [%]": 100 * float(ds.max_abs_strain),
                "z_min [mm]": 1e3 * float(ds.z_min),
                "fitness (eq. 22)": float(ds.fitness),
            }
        )
    table = pd.DataFrame(rows).sort_values(["target", "rods"])
    return table.to_markdown(index=False, floatfmt=".4g")


def _search_progress(path: Path) -> str:
    """Per design history: when the search found its first valid design, and its end."""
    import numpy as np
    import pandas as pd
    import xarray as xr

    rows = []
    for nc in sorted(path.glob("*_s*.nc")):
        if nc.stem.endswith("_best"):
            continue
        h = xr.load_dataset(nc)
        valid = np.isfinite(h.fitness.values).any(axis=1)
        first = int(np.argmax(valid)) if valid.any() else None
        rows.append(
            {
                "target": h.attrs["target_name"],
                "rods": int(h.attrs["rods"]),
                "optimizer": h.attrs["optimizer"],
                "seed": int(h.attrs["seed"]),
                "generations": h.sizes["generation"],
                "first valid generation": "none" if first is None else first,
                "simulations until then": "" if first is None else int(h.n_simulations[first]),
                "simulations (search)": int(h.n_simulations[-1]),
                "best (search)": float(h.best_fitness_so_far[-1]),
            }
        )
    return pd.DataFrame(rows).to_markdown(index=False, floatfmt=".4g")


#: (max node distance in m, relative fitness error) pairs: how the choice moves with them.
THRESHOLDS = ((1e-3, 1e-2), (1e-3, 2e-2), (1e-3, 5e-2), (1e-3, float("inf")), (2e-3, 5e-2))


def _accuracy_thresholds(path: Path) -> str:
    """The cheapest setting within other thresholds, on every rankable target."""
    import pandas as pd
    import xarray as xr

    from gridshell.studies.accuracy import choose_default

    ds = xr.load_dataset(path)
    rankable = [str(t) for t, r in zip(ds.target.values, ds.rankable.values, strict=True) if r]
    rows = []
    for distance, rtol in THRESHOLDS:
        run = choose_default(ds, distance, rtol)
        row = {"max dist [mm]": 1e3 * distance, "fitness err [%]": 1e2 * rtol}
        row["cheapest setting"] = "none" if run is None else str(ds.label.values[run])
        for t in rankable:
            sel = ds.sel(target=t)
            for label, var, scale in (
                ("wall [ms]", "wall_time", 1e3),
                ("max dist [mm]", "max_distance", 1e3),
                ("fitness err [%]", "fitness_rel_error", 1e2),
            ):
                value = float("nan") if run is None else scale * float(sel[var][run])
                row[f"{t} {label}"] = value
        rows.append(row)
    return pd.DataFrame(rows).to_markdown(index=False, floatfmt=".4g")


def _pipeline_jobs(path: Path) -> str:
    """Per rule of the study: jobs, summed and longest wall time, summed CPU time (Snakemake
    benchmark files), and the whole run's wall time from the first and last timestamps of
    the newest Snakemake log of the run directory."""
    import pandas as pd

    rows = []
    for tsv in sorted(path.rglob("*.tsv")):
        t = pd.read_csv(tsv, sep="\t")
        rule = str(tsv.parent.relative_to(path))
        rule = f"{rule}/{tsv.stem}" if rule == "studies" else rule  # one job per study
        rows.append({"rule": rule, "s": float(t.s.iloc[0]), "cpu": float(t.cpu_time.iloc[0])})
    jobs = pd.DataFrame(rows)
    table = (
        jobs.groupby("rule")
        .agg(jobs=("s", "size"), wall=("s", "sum"), longest=("s", "max"), cpu=("cpu", "sum"))
        .reset_index()
    )
    table.columns = ["rule (benchmark file)", "jobs", "summed wall [s]", "longest [s]", "CPU [s]"]
    table = table.astype(object)
    logs = sorted((path.parents[1] / ".snakemake" / "log").glob("*.snakemake.log"))
    if logs:
        text = logs[-1].read_text()
        stamps = re.findall(r"^\[(\w{3} \w{3} +\d+ [\d:]+ \d{4})\]$", text, re.MULTILINE)
        start = re.search(r"Date: ([\d-]+ [\d:]+)", text)
        done = re.findall(r"^(\d+) of \d+ steps \(100%\) done$", text, re.MULTILINE)
        if stamps and start and done:
            begin = dt.datetime.strptime(start.group(1), "%Y-%m-%d %H:%M:%S")
            end = dt.datetime.strptime(re.sub(" +", " ", stamps[-1]), "%a %b %d %H:%M:%S %Y")
            table.loc[len(table)] = [
                "whole run incl. jobs without a benchmark file, wall clock (Snakemake log)",
                int(done[-1]),
                (end - begin).total_seconds(),
                None,
                None,
            ]
    return table.to_markdown(index=False, floatfmt=".1f", missingval="")


SOURCES = {
    "summary": Source("results/tables/summary.md", STUDY),
    "table2": Source("results/tables/table2.md", STUDY),
    "joint_methods": Source("results/studies/solvers/solvers.nc", STUDY, _solver_study),
    "accuracy_pareto": Source("results/studies/accuracy/accuracy_pareto.md", STUDY),
    "accuracy_chosen": Source("results/studies/accuracy/accuracy_chosen.md", STUDY),
    "accuracy_cost": Source("results/studies/accuracy/accuracy.nc", STUDY, _accuracy_cost),
    "accuracy_exponents": Source(
        "results/studies/accuracy/accuracy.nc", STUDY, _accuracy_exponents
    ),
    "accuracy_reference": Source(
        "results/studies/accuracy/accuracy.nc", STUDY, _accuracy_reference
    ),
    "accuracy_thresholds": Source(
        "results/studies/accuracy/accuracy.nc", STUDY, _accuracy_thresholds
    ),
    "initial_guesses": Source("results/initial", STUDY, _initial_guesses),
    "search_progress": Source("results/design", STUDY, _search_progress),
    "seeds": Source("results/benchmarks/seeds/seeds.md", "python benchmarks/seeds.py"),
    "pipeline_jobs": Source("results/benchmarks", STUDY, _pipeline_jobs),
    "paper_table2": Source(
        "results/table2/table2.md", "gridshell simulate --paper-table2 --out-dir results/table2"
    ),
    "paper_table2_parametric": Source(
        "results/table2_parametric/table2.md",
        "gridshell simulate --paper-table2 --final-angle parametric "
        "--out-dir results/table2_parametric",
    ),
    "forward": Source("results/benchmarks/forward.md", "python benchmarks/forward.py"),
    "forward_summary": Source(
        "results/benchmarks/forward_summary.md", "python benchmarks/forward.py"
    ),
    "equilibria": Source("results/benchmarks/equilibria.md", "python benchmarks/equilibria.py"),
    "optimizers": Source(
        "results/benchmarks/optimizers/optimizers.md", "python benchmarks/optimizers.py"
    ),
}


def _git(root: Path, *args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(root), *args], capture_output=True, text=True, check=True
    ).stdout.strip()


def provenance(root: Path, name: str, command: str | None = None) -> str:
    """One line: command (``command``, default the source's), commit of ``root`` (clean or
    not), when the source was written."""
    source = SOURCES[name]
    commit = _git(root, "rev-parse", "HEAD")
    dirty = _git(root, "status", "--porcelain", "--untracked-files=no")
    written = dt.datetime.fromtimestamp((root / source.path).stat().st_mtime, dt.UTC)
    return (
        f"Generated by `{command or source.command}` at commit {commit} "
        f"({'uncommitted changes in the tree' if dirty else 'clean tree'}); "
        f"source `{source.path}`, written {written:%Y-%m-%d %H:%M} UTC."
    )


def snapshot(root: Path, name: str, tables: Path, command: str | None = None) -> Path:
    """Copy the generated table ``name`` from the run directory ``root`` into
    ``tables/<name>.md`` with its provenance line (``command``: the exact invocation, when it
    differs from the source's usual command)."""
    source = SOURCES[name]
    path = root / source.path
    if not path.exists():
        raise FileNotFoundError(f"{name}: {path} does not exist (run `{source.command}`)")
    table = source.render(path) if source.render else path.read_text(encoding="utf-8")
    if not table.lstrip().startswith("|"):
        raise ValueError(f"{name}: {path} is not a Markdown table")
    out = tables / f"{name}.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    text = f"# {name}\n\n{provenance(root, name, command)}\n\n{table.strip()}\n"
    out.write_text(text, encoding="utf-8")
    return out


def snapshot_table(path: Path) -> str:
    """The table of a snapshot file (everything from its first table row)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith("|")), None)
    if start is None:
        raise ValueError(f"{path} holds no Markdown table")
    return "\n".join(lines[start:]).strip()


def snapshot_provenance(path: Path) -> str:
    return next(
        (line for line in path.read_text(encoding="utf-8").splitlines() if line.startswith("Gen")),
        "",
    )


def write_index(tables: Path) -> Path:
    """``tables/README.md``: every snapshot with the commit that produced it."""
    lines = [
        "# Generated tables",
        "",
        "Snapshots of generated tables, shown in README.md and docs/*.md between "
        "`<!-- table: <name> -->` and `<!-- end table -->` markers. "
        "`python -m gridshell.reporting.docs_tables snapshot <run dir>` copies them from a run "
        "on a clean checkout, `... update` rewrites the marked blocks, `... check` "
        "(run by the tests) finds blocks that differ from their snapshot.",
        "",
        "| snapshot | provenance |",
        "|---|---|",
    ]
    for path in sorted(tables.glob("*.md")):
        if path.name != INDEX:
            prov = snapshot_provenance(path).replace("|", "\\|")
            lines.append(f"| [{path.stem}]({path.name}) | {prov} |")
    have = {p.stem for p in tables.glob("*.md")}
    absent = [f"`{n}` (`{SOURCES[n].command}`)" for n in SOURCES if n not in have]
    if absent:
        lines += ["", "Generators without a snapshot here: " + ", ".join(absent) + "."]
    out = tables / INDEX
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out


def _columns(table: str, wanted: list[str] | None) -> str:
    """The table with only the ``wanted`` columns (None: all), empty values shown as "–"."""
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in table.splitlines()]
    header = rows[0]
    missing = [w for w in wanted or [] if w not in header]
    if missing:
        raise KeyError(f"columns {missing} not in {header}")
    keep = [header.index(w) for w in wanted] if wanted else range(len(header))
    rows = [[row[i] for i in keep] for row in rows]
    rows = rows[:2] + [["–" if c in ("nan", "") else c for c in row] for row in rows[2:]]
    return "\n".join("| " + " | ".join(row) + " |" for row in rows)


def parse_spec(spec: str) -> tuple[str, list[str] | None]:
    """``name`` or ``name; columns: a | b`` -> (name, columns or None)."""
    name, _, rest = spec.partition(";")
    rest = rest.strip()
    if not rest:
        return name.strip(), None
    if not rest.startswith("columns:"):
        raise ValueError(f"table marker {spec!r}: expected 'name' or 'name; columns: a | b'")
    return name.strip(), [c.strip() for c in rest.removeprefix("columns:").split("|")]


def render_block(spec: str, doc: Path, tables: Path) -> str:
    """The content a block marked with ``spec`` in the document ``doc`` must hold."""
    name, columns = parse_spec(spec)
    path = tables / f"{name}.md"
    if not path.exists():
        raise FileNotFoundError(f"{doc}: table marker names {name!r}, but {path} does not exist")
    table = _columns(snapshot_table(path), columns)
    link = Path(os.path.relpath(path.resolve(), doc.resolve().parent)).as_posix()
    return f"{table}\n\n*Generated table, provenance: [{link}]({link}).*\n"


def documents(repo: Path = REPO) -> list[Path]:
    return [repo / "README.md", *sorted((repo / "docs").glob("*.md"))]


def update(repo: Path = REPO) -> list[Path]:
    """Rewrite every marked block from its snapshot (a block naming a missing snapshot is left
    as it is and reported by :func:`check`); returns the documents that changed."""
    changed = []
    for doc in documents(repo):
        text = doc.read_text(encoding="utf-8")

        def fill(m, doc=doc):
            try:
                return m["open"] + render_block(m["spec"], doc, repo / TABLES) + m["close"]
            except (OSError, KeyError, ValueError):
                return m[0]

        new = BLOCK.sub(fill, text)
        if new != text:
            doc.write_text(new, encoding="utf-8")
            changed.append(doc)
    return changed


def check(repo: Path = REPO) -> list[str]:
    """Problems: blocks that differ from their snapshot, name a missing one, or are not closed."""
    problems = []
    for doc in documents(repo):
        text = doc.read_text(encoding="utf-8")
        if len(MARKER.findall(text)) != len(BLOCK.findall(text)):
            problems.append(f"{doc.name}: a table marker without its '<!-- end table -->'")
        for m in BLOCK.finditer(text):
            line = text[: m.start()].count("\n") + 1
            try:
                expected = render_block(m["spec"], doc, repo / TABLES)
            except (OSError, KeyError, ValueError) as exc:
                problems.append(f"{doc.name}:{line}: {exc}")
                continue
            if m["body"] != expected:
                problems.append(
                    f"{doc.name}:{line}: block '{m['spec']}' differs from its snapshot "
                    "(python -m gridshell.reporting.docs_tables update)"
                )
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--repo",
        type=Path,
        default=REPO,
        help="checkout whose docs to write (default: %(default)s)",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    snap = sub.add_parser("snapshot", help="copy generated tables from a run directory")
    snap.add_argument("root", type=Path, help="checkout the generators ran in")
    snap.add_argument("--names", nargs="+", choices=list(SOURCES), help="default: all present")
    snap.add_argument(
        "--invocation", help="the generator's exact command line, if not the usual one"
    )
    sub.add_parser("update", help="rewrite the marked blocks from the snapshots")
    sub.add_parser("check", help="exit 1 if a marked block differs from its snapshot")
    args = parser.parse_args(argv)
    tables = args.repo / TABLES
    if args.command == "snapshot":
        names = args.names or [n for n in SOURCES if (args.root / SOURCES[n].path).exists()]
        for name in names:
            print(f"wrote {snapshot(args.root, name, tables, args.invocation)}")
        print(f"wrote {write_index(tables)}")
        return 0
    if args.command == "update":
        for doc in update(args.repo):
            print(f"updated {doc}")
        return 0
    problems = check(args.repo)
    print("\n".join(problems) or "every marked table matches its snapshot")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
