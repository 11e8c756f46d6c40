"""Targets from a config mapping or a height formula text.

The workflow's config names each target either by a paper kind, with
optional parameter overrides, or by a formula z = f(x, y) in x and y over
semi-axes a, b.  Keys are checked here so that a typo is reported with the
keys allowed instead of being ignored.  Lengths are in metres.  A target file
(:func:`target_from_file`, the CLI's ``--target-file``) holds the same
``surface`` mapping in YAML or JSON.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import yaml

from gridshell.surfaces.targets import (
    BUILTIN_FORMULAS,
    KINDS,
    PAPER_TARGETS,
    Target,
    builtin_target,
    paper_parameters,
)

_FORMULA_KEYS = ("formula", "a", "b")  # required for a formula target; "kind" is optional


def formula_target(name: str, formula: str, a: float, b: float) -> Target:
    """A user target z = f(x, y) (formula text in x, y, metres) over semi-axes a, b (m)."""
    return Target(name=name, a=a, b=b, params={}, kind="formula", formula=formula)


def target_from_config(name: str, spec: Mapping) -> Target:
    """Target from a config mapping.

    Either ``{"kind": "<paper target>"}`` with optional parameter overrides
    given as keys (``{"kind": "paraboloid", "h_P": 0.3}``) or under
    ``"params"``, or ``{"formula": "...", "a": 0.6, "b": 0.4}`` (``"kind":
    "formula"`` optional).
    """
    if not isinstance(spec, Mapping):
        raise ValueError(f"target {name!r}: spec must be a mapping, got {type(spec).__name__}")
    if "formula" in spec or spec.get("kind") == "formula":
        return _formula_from_config(name, spec)
    if "kind" not in spec:
        raise ValueError(
            f"target {name!r}: spec needs 'kind' ({', '.join(PAPER_TARGETS)}) or 'formula'"
        )
    kind = spec["kind"]
    if kind not in PAPER_TARGETS:
        raise ValueError(f"target {name!r}: unknown kind {kind!r} (valid: {', '.join(KINDS)})")
    overrides = {k: v for k, v in spec.items() if k not in ("kind", "params")}
    nested = spec.get("params", {})
    if not isinstance(nested, Mapping):
        raise ValueError(f"target {name!r}: 'params' must be a mapping")
    allowed = BUILTIN_FORMULAS[kind][1]
    unknown = sorted((set(overrides) | set(nested)) - set(allowed))
    if unknown:
        raise ValueError(
            f"target {name!r} ({kind}): unknown keys {unknown} "
            f"(allowed: kind, params, {', '.join(allowed)})"
        )
    return builtin_target(name, kind, paper_parameters(kind) | dict(nested) | overrides)


def _formula_from_config(name: str, spec: Mapping) -> Target:
    """A formula target from ``{"formula", "a", "b"}`` (and optionally ``"kind"``)."""
    unknown = sorted(set(spec) - {"kind", *_FORMULA_KEYS})
    missing = sorted(set(_FORMULA_KEYS) - set(spec))
    if unknown or missing:
        raise ValueError(
            f"target {name!r} (formula): unknown keys {unknown}, missing keys {missing} "
            f"(expected: {', '.join(_FORMULA_KEYS)})"
        )
    return formula_target(name, spec["formula"], spec["a"], spec["b"])


def target_from_file(path) -> Target:
    """The target of a YAML or JSON file ``{surface: <as targets.<name>.surface in the config>,
    name: <optional, default the file's stem>}``; ValueError naming the file and the key."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"target file {str(path)!r} does not exist")
    try:
        spec = yaml.safe_load(path.read_text(encoding="utf-8"))  # JSON is YAML
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        detail = " ".join(str(exc).split())  # the parser's message spans lines
        raise ValueError(f"target file {str(path)!r}: not YAML or JSON: {detail}") from None
    if not isinstance(spec, Mapping) or not isinstance(spec.get("surface"), Mapping):
        raise ValueError(
            f"target file {str(path)!r}: needs a 'surface' mapping, as targets.<name>.surface "
            'in the config (e.g. surface: {formula: "0.3*(1 - x**2 - y**2)", a: 1, b: 1})'
        )
    unknown = sorted(set(spec) - {"surface", "name"})
    if unknown:
        raise ValueError(
            f"target file {str(path)!r}: unknown keys {unknown} (allowed: surface, name)"
        )
    name = str(spec.get("name", path.stem))
    try:
        return target_from_config(name, spec["surface"])
    except ValueError as exc:
        raise ValueError(f"target file {str(path)!r}, key surface: {exc}") from None
