"""Safe parsing of user height-field formulas z = f(x, y).

The text is parsed with :mod:`ast` and the tree is walked node by node into a
sympy expression; only numbers, the names ``x``, ``y``, ``pi``, ``e``, user
constants, the operators ``+ - * / **`` and a fixed set of functions are
accepted.  User text is never evaluated.  Lengths are in metres.
"""

from __future__ import annotations

import ast
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import sympy

#: The sympy symbols of the two coordinates (m).
X, Y = sympy.symbols("x y", real=True)

#: Allowed functions: name -> (sympy function, number of arguments).
FUNCTIONS: dict[str, tuple[Callable, int]] = {
    "sqrt": (sympy.sqrt, 1),
    "exp": (sympy.exp, 1),
    "log": (sympy.log, 1),
    "sin": (sympy.sin, 1),
    "cos": (sympy.cos, 1),
    "tan": (sympy.tan, 1),
    "asin": (sympy.asin, 1),
    "acos": (sympy.acos, 1),
    "atan": (sympy.atan, 1),
    "atan2": (sympy.atan2, 2),
    "sinh": (sympy.sinh, 1),
    "cosh": (sympy.cosh, 1),
    "tanh": (sympy.tanh, 1),
    "abs": (sympy.Abs, 1),
}
_BUILTIN_NAMES = {"x": X, "y": Y, "pi": sympy.pi, "e": sympy.E}
_BINARY = {
    ast.Add: lambda u, v: u + v,
    ast.Sub: lambda u, v: u - v,
    ast.Mult: lambda u, v: u * v,
    ast.Div: lambda u, v: u / v,
    ast.Pow: lambda u, v: u**v,
}
_UNARY = {ast.UAdd: lambda u: u, ast.USub: lambda u: -u}
_MAX_LENGTH = 2000
_MAX_EXPONENT = 1000


class FormulaError(ValueError):
    """A height formula that cannot be accepted; the message quotes it."""


def _fail(text: str, problem: str) -> FormulaError:
    return FormulaError(f"bad height formula {text!r}: {problem}")


#: Offset (relative to max(1, |argument|)) at which a removable singularity is evaluated.
REMOVABLE_STEP = 1e-7


def lambdify_stack(exprs, symbols) -> Callable[..., np.ndarray]:
    """numpy callable of ``symbols`` -> float array (len(exprs), *broadcast shape).

    Constants are broadcast to the input shape (each value is written into
    its row of the output, which broadcasts it).  Invalid operations (e.g.
    sqrt of a negative number) give NaN without a warning; callers decide
    what a NaN means.  A NaN at an isolated point where the expression has a
    limit, such as 0/0 in the derivative x / sqrt(x**2 + y**2) of a smooth
    height cos(sqrt(x**2 + y**2)) at its apex, is replaced by the mean of the
    values at ``REMOVABLE_STEP`` on both sides of it along every argument
    (the limit, to O(step**2)), when those are all finite.
    """
    raw = sympy.lambdify(symbols, list(exprs), "numpy", cse=True)

    def stack(args) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            values = raw(*args)
        out = np.empty((len(values), *args[0].shape))
        for row, value in enumerate(values):
            out[row] = value
        return out

    def evaluate(*args):
        args = np.broadcast_arrays(*(np.asarray(arg, dtype=float) for arg in args))
        out = stack(args)
        if np.isnan(out).any():
            _remove_singularities(out, args, stack)
        return out

    return evaluate


def _remove_singularities(out: np.ndarray, args, stack) -> None:
    """Replace in ``out`` the NaNs at points whose neighbours on both sides along every
    argument are finite by their mean (see :func:`lambdify_stack`)."""
    points = np.isnan(out).any(axis=0)
    at = [np.atleast_1d(a[points]) for a in args]
    around = []
    for k in range(len(at)):
        step = REMOVABLE_STEP * np.maximum(1.0, np.abs(at[k]))
        for sign in (1.0, -1.0):
            moved = [a + sign * step if j == k else a for j, a in enumerate(at)]
            around.append(stack(moved))
    mean = np.mean(around, axis=0)
    values = out[:, points]
    fixable = np.isnan(values) & np.all(np.isfinite(around), axis=0)
    values[fixable] = mean[fixable]
    out[:, points] = values


def _vectorise(expr: sympy.Expr) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """numpy callable (x, y) -> array of the broadcast input shape (see lambdify_stack)."""
    stacked = lambdify_stack([expr], (X, Y))
    return lambda x, y: stacked(x, y)[0]


@dataclass(frozen=True)
class HeightFormula:
    """A parsed height field z = f(x, y) (metres) with vectorised derivatives.

    ``f``, ``f_x``, ``f_y``, ``f_xx``, ``f_xy``, ``f_yy`` take numpy arrays
    x, y (m) that broadcast together and return arrays of that shape.
    """

    text: str
    expr: sympy.Expr
    f: Callable = field(init=False, repr=False, compare=False)
    f_x: Callable = field(init=False, repr=False, compare=False)
    f_y: Callable = field(init=False, repr=False, compare=False)
    f_xx: Callable = field(init=False, repr=False, compare=False)
    f_xy: Callable = field(init=False, repr=False, compare=False)
    f_yy: Callable = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        fx, fy = sympy.diff(self.expr, X), sympy.diff(self.expr, Y)
        derived = {
            "f": self.expr,
            "f_x": fx,
            "f_y": fy,
            "f_xx": sympy.diff(fx, X),
            "f_xy": sympy.diff(fx, Y),
            "f_yy": sympy.diff(fy, Y),
        }
        for name, expr in derived.items():
            object.__setattr__(self, name, _vectorise(expr))

    def __reduce__(self):
        # lambdified callables do not pickle; rebuild them from the expression.
        return (HeightFormula, (self.text, self.expr))

    def is_symmetric_xy(self) -> bool:
        """True when f(x, y) == f(y, x) identically (symbolic check)."""
        swapped = self.expr.subs({X: Y, Y: X}, simultaneous=True)
        return sympy.simplify(self.expr - swapped) == 0


def _check_constants(text: str, constants: dict[str, float]) -> dict[str, sympy.Float]:
    """Validate user constants: identifiers, not reserved, finite real numbers."""
    checked = {}
    for name, value in constants.items():
        if not (isinstance(name, str) and name.isidentifier()):
            raise _fail(text, f"constant name {name!r} is not an identifier")
        if name in _BUILTIN_NAMES or name in FUNCTIONS:
            raise _fail(text, f"constant name {name!r} is reserved")
        if (
            isinstance(value, bool)
            or not isinstance(value, numbers.Real)
            or not math.isfinite(value)
        ):
            raise _fail(text, f"constant {name!r} = {value!r} is not a finite number")
        checked[name] = sympy.Float(float(value))
    return checked


class _Builder:
    """Walks an ``ast`` expression tree into a sympy expression (whitelist only)."""

    def __init__(self, text: str, names: dict[str, sympy.Expr]):
        self.text = text
        self.names = names

    def build(self, node: ast.AST) -> sympy.Expr:
        if isinstance(node, ast.Constant):
            return self._constant(node.value)
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            left, right = self.build(node.left), self.build(node.right)
            if isinstance(node.op, ast.Pow):
                self._check_exponent(right)
            return _BINARY[type(node.op)](left, right)
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](self.build(node.operand))
        if isinstance(node, ast.Call):
            return self._call(node)
        what = type(getattr(node, "op", node)).__name__
        raise _fail(self.text, f"unsupported syntax ({what})")

    def _constant(self, value) -> sympy.Expr:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _fail(self.text, f"literal {value!r} is not a real number")
        if isinstance(value, float) and not math.isfinite(value):
            raise _fail(self.text, f"literal {value!r} is not finite")
        return sympy.Integer(value) if isinstance(value, int) else sympy.Float(value)

    def _name(self, name: str) -> sympy.Expr:
        if name in self.names:
            return self.names[name]
        if name in FUNCTIONS:
            raise _fail(self.text, f"function {name!r} used without a call")
        allowed = ", ".join(sorted(self.names))
        raise _fail(self.text, f"unknown name {name!r} (allowed: {allowed})")

    def _call(self, node: ast.Call) -> sympy.Expr:
        if not isinstance(node.func, ast.Name):
            what = type(node.func).__name__
            raise _fail(self.text, f"only calls of named functions are allowed (not of {what})")
        name = node.func.id
        if name not in FUNCTIONS:
            allowed = ", ".join(FUNCTIONS)
            raise _fail(self.text, f"call of unknown function {name!r} (allowed: {allowed})")
        function, arity = FUNCTIONS[name]
        if node.keywords:
            raise _fail(self.text, f"keyword arguments are not allowed in {name}()")
        if any(isinstance(arg, ast.Starred) for arg in node.args):
            raise _fail(self.text, f"starred arguments are not allowed in {name}()")
        if len(node.args) != arity:
            raise _fail(self.text, f"{name}() takes {arity} argument(s), got {len(node.args)}")
        return function(*(self.build(arg) for arg in node.args))

    def _check_exponent(self, exponent: sympy.Expr) -> None:
        """Refuse huge numeric exponents (exact big-integer powers never finish)."""
        if exponent.is_number and not abs(exponent) <= _MAX_EXPONENT:
            raise _fail(self.text, f"exponent {exponent} is too large (limit {_MAX_EXPONENT})")


def _is_finite_float(number: sympy.Number) -> bool:
    try:
        return math.isfinite(float(number))
    except (OverflowError, TypeError):
        return False


def _parse_tree(text: str) -> ast.Expression:
    if not isinstance(text, str):
        raise FormulaError(f"bad height formula {text!r}: formula must be a string")
    if not text.strip():
        raise _fail(text, "empty formula")
    if len(text) > _MAX_LENGTH:
        raise _fail(text[:40] + "...", f"longer than {_MAX_LENGTH} characters")
    try:
        return ast.parse(text.strip(), mode="eval")
    except SyntaxError as err:
        raise _fail(text, f"syntax error ({err.msg})") from None


def parse_height_formula(text: str, constants: dict[str, float] | None = None) -> HeightFormula:
    """Parse ``text`` (a formula in x, y, metres) into a :class:`HeightFormula`.

    ``constants`` maps extra names to finite numbers substituted into the
    formula.  Raises :class:`FormulaError` for anything outside the whitelist.
    """
    tree = _parse_tree(text)
    names = dict(_BUILTIN_NAMES) | _check_constants(text, constants or {})
    try:
        expr = _Builder(text, names).build(tree.body)
    except RecursionError:
        raise _fail(text, "nested too deeply") from None
    if expr.has(sympy.zoo, sympy.oo, -sympy.oo, sympy.nan) or not all(
        _is_finite_float(n) for n in expr.atoms(sympy.Number)
    ):
        raise _fail(text, "contains a non-finite value (e.g. division by zero or overflow)")
    if any(sub.is_number and sub.is_real is False for sub in sympy.preorder_traversal(expr)):
        raise _fail(text, "is not real-valued (e.g. a fractional power of a negative number)")
    return HeightFormula(text, expr)
