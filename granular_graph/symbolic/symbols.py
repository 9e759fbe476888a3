"""The symbols every symbolic result is written in (one place, so strings round-trip).

Contract
--------
Symbols carry no assumptions, so ``sympy.sympify(str(expr))`` gives back an
expression equal to ``expr`` (a user reading the CLI's JSON gets the same
symbols).  Angles are in radians.

* ``ALPHA`` (``alpha``): the bend of the seed's network, or of a scene whose
  bends are all equal; :func:`angle_symbol` numbers the others ``alpha_1``, ...
* ``T_S``, ``T_C``, ``T_M``: the seed's coefficients as symbols of per-exit monomials.
* ``F_I`` (``F_i``): the incident amplitude.

Examples
--------
>>> import sympy
>>> sympy.sympify("cos(alpha)") == sympy.cos(ALPHA)
True
>>> angle_symbol(0), angle_symbol(2)
(alpha, alpha_2)
"""

from __future__ import annotations

import sympy as sp

__all__ = ["ALPHA", "T_S", "T_C", "T_M", "F_I", "angle_symbol", "mass_symbol", "prefactor_symbol"]

ALPHA = sp.Symbol("alpha")
T_S, T_C, T_M = sp.symbols("T_S T_C T_M")
F_I = sp.Symbol("F_i")


def angle_symbol(k: int) -> sp.Symbol:
    """``alpha`` for k = 0, else ``alpha_k``."""
    return ALPHA if k == 0 else sp.Symbol(f"alpha_{k}")


def mass_symbol(k: int) -> sp.Symbol:
    """Bead mass of bead kind ``k`` of a scene (only ratios of them enter)."""
    return sp.Symbol(f"m_{k}")


def prefactor_symbol(k: int) -> sp.Symbol:
    """Prefactor A_k of bead kind ``k``, with V_eff = A_k F^(5/6)."""
    return sp.Symbol(f"A_{k}")
