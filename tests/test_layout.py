"""The package layout keeps its promises: layers import only downwards, no module imports
another's private names, and modules stay short unless their docstring says why not."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "gridshell"
#: Lower layers never import higher ones (same rank: independent of each other).
LAYERS = {
    "surfaces": 0,
    "design": 1,
    "solvers": 1,
    "mechanics": 2,
    "simulation": 3,
    "io": 4,
    "optimize": 5,
    "studies": 6,
    "reporting": 7,
    "pipeline": 8,
    "build": 8,
    "cli": 9,
    "__main__": 10,
}
MAX_LINES = 400
LONG_MODULE_MARK = "longer than 400 lines because"
SOURCES = sorted(
    p
    for folder in ("src", "tests", "workflow/scripts", "benchmarks")
    for p in (ROOT / folder).rglob("*.py")
    if ".venv" not in p.parts
)
MODULES = sorted(PACKAGE.rglob("*.py"))


def _imports(path: Path):
    """(module, names) of every ``from gridshell... import names`` and ``import gridshell...``."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("gridshell"):
            yield node.module, [alias.name for alias in node.names]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("gridshell"):
                    yield alias.name, []


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_name_is_imported_across_modules(path):
    private = [
        f"{module}.{name}"
        for module, names in _imports(path)
        for name in names
        if name.startswith("_") and name != "__version__"
    ]
    private += [
        module
        for module, _ in _imports(path)
        if any(p.startswith("_") for p in module.split(".")[1:] if p != "__main__")
    ]
    assert not private, f"{path.relative_to(ROOT)} imports private names {private}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_layers_import_only_downwards(path):
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    if parts == ("__init__",):
        return  # the package root re-exports the public API of every layer
    own = LAYERS[parts[0]]
    upward = [
        module
        for module, _ in _imports(path)
        if _layer(module) is not None and LAYERS[_layer(module)] > own
    ]
    assert not upward, f"{path.relative_to(PACKAGE)} (layer {parts[0]}) imports {upward}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_stay_short_or_say_why(path):
    lines = len(path.read_text().splitlines())
    docstring = ast.get_docstring(ast.parse(path.read_text())) or ""
    explained = LONG_MODULE_MARK in " ".join(docstring.split())
    short_or_explained = lines <= MAX_LINES or explained
    assert short_or_explained, (
        f"{path.relative_to(PACKAGE)} has {lines} lines; split it or state in its docstring "
        f"why it is {LONG_MODULE_MARK} ..."
    )


def test_the_package_root_exports_what_it_lists():
    import gridshell

    missing = [name for name in gridshell.__all__ if not hasattr(gridshell, name)]
    assert not missing
    assert {"Target", "Design", "SimulationSettings", "simulate", "run_design"} <= set(
        gridshell.__all__
    )
