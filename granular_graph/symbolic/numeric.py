"""The one bridge from sympy expressions to numpy functions.

Contract
--------
:func:`to_numeric` turns a sympy expression into a numpy-vectorised function
whose positional arguments are exactly ``args``, in that order (no implicit
ordering: the caller states it, and :func:`canonical_args` gives the documented
default -- ``alpha``, then ``alpha_1``, ``alpha_2``, ..., then every other
symbol by name).  It is :func:`sympy.lambdify` with ``cse=True`` on the numpy
module, and it refuses strings: expressions typed by users are never
lambdified (``sympify`` would ``eval`` them).  Results broadcast like numpy
ufuncs; scalars in give a float out.

Examples
--------
>>> import numpy as np
>>> from granular_graph.symbolic import coefficients
>>> from granular_graph.symbolic.symbols import ALPHA
>>> t_s = to_numeric(coefficients()["T_S"], [ALPHA])
>>> round(t_s(np.radians(35.0)), 10)
0.6512753888
>>> [round(float(x), 10) for x in t_s(np.radians([30.0, 45.0]))]
[0.6437907648, 0.6597539554]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import sympy as sp

from ..errors import GranularGraphError

__all__ = ["SymbolicError", "NumericFunction", "to_numeric", "canonical_args"]


class SymbolicError(GranularGraphError):
    """A symbolic request that cannot be honoured (a string to lambdify, a missing argument)."""


@dataclass(frozen=True)
class NumericFunction:
    """A numpy function of ``args`` (Symbols, in this order) computing ``expr``.

    Attributes
    ----------
    expr : sympy.Expr
    args : tuple of Symbol
    """

    expr: sp.Expr
    args: tuple
    _fn: Callable

    def __call__(self, *values):
        if len(values) != len(self.args):
            names = ", ".join(str(a) for a in self.args)
            raise SymbolicError(f"this function takes {len(self.args)} argument(s) ({names}), got {len(values)}")
        arrays = [np.asarray(v, dtype=float) for v in values]
        shape = np.broadcast_shapes(*(a.shape for a in arrays)) if arrays else ()
        out = np.asarray(self._fn(*arrays), dtype=float)
        # A constant expression lambdifies to a scalar; give it the arguments' shape.
        out = np.broadcast_to(out, shape).copy() if out.shape != shape else out
        return float(out) if out.ndim == 0 else out


def canonical_args(expr: sp.Expr) -> tuple:
    """The documented default argument order of ``expr``'s free symbols.

    ``alpha`` first, then ``alpha_1``, ``alpha_2``, ... by number, then every
    other symbol by name.

    Examples
    --------
    >>> a, a2, m = sp.symbols("alpha alpha_2 m_0")
    >>> canonical_args(m * sp.cos(a2) + a)
    (alpha, alpha_2, m_0)
    """

    def key(s):
        name = s.name
        if name == "alpha":
            return (0, 0, name)
        if name.startswith("alpha_") and name[6:].isdigit():
            return (1, int(name[6:]), name)
        return (2, 0, name)

    return tuple(sorted(expr.free_symbols, key=key))


def to_numeric(expr: sp.Expr, args: Sequence[sp.Symbol]) -> NumericFunction:
    """Compile ``expr`` into a vectorised numpy function of ``args`` (in that order).

    Parameters
    ----------
    expr : sympy.Expr
        A sympy expression built by code (never a string).
    args : sequence of sympy.Symbol
        The positional arguments of the result; every free symbol of ``expr``
        must be among them.

    Raises
    ------
    SymbolicError
        If ``expr`` is a string or not a sympy expression, an argument is not a
        Symbol, or a free symbol of ``expr`` is not an argument.

    Examples
    --------
    >>> a = sp.Symbol("alpha")
    >>> f = to_numeric(sp.cos(a) ** 2, [a])
    >>> f(0.0)
    1.0
    >>> to_numeric("cos(alpha)", [a])
    Traceback (most recent call last):
    ...
    granular_graph.symbolic.numeric.SymbolicError: to_numeric takes a sympy expression built by code, got the string 'cos(alpha)'; strings are never lambdified (build the expression with sympy instead)
    """
    if isinstance(expr, str):
        raise SymbolicError(
            f"to_numeric takes a sympy expression built by code, got the string {expr!r}; strings are "
            "never lambdified (build the expression with sympy instead)"
        )
    if not isinstance(expr, sp.Basic):
        raise SymbolicError(f"to_numeric takes a sympy expression, got {type(expr).__name__} {expr!r}")
    args = tuple(args)
    for a in args:
        if not isinstance(a, sp.Symbol):
            raise SymbolicError(f"to_numeric: every argument must be a sympy Symbol, got {a!r}")
    missing = sorted(expr.free_symbols - set(args), key=sp.default_sort_key)
    if missing:
        raise SymbolicError(
            f"to_numeric: the expression has free symbol(s) {', '.join(map(str, missing))} that are not "
            f"among the arguments ({', '.join(map(str, args)) or 'none'}); add them to args"
        )
    return NumericFunction(expr, args, sp.lambdify(args, expr, modules="numpy", cse=True))
