"""Targets from a config mapping or a height formula text.

The workflow's config names each target either by a paper kind, with
optional parameter overrides, or by a formula z = f(x, y) in x and y over
semi-axes a, b.  Keys are checked here so that a typo is reported with the
keys allowed instead of being ignored.  Lengths are in metres.
"""

from __future__ import annotations

from collections.abc import Mapping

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
