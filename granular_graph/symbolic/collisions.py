r"""Junction coefficients derived from quasi-particle collisions.

Contract
--------
* :func:`seed_derivations` sets up the seed's own collision equations for the
  symmetric split, the corner and the symmetric merge (hard spheres of mass
  :math:`m_{eff}`, momentum along the constrained axis, energy), solves them with
  :func:`sympy.solve`, picks the physical root (the reason is stated in each
  :class:`Derivation`) and maps the velocity ratio to an amplitude ratio through
  :math:`V_{eff} \propto F^{5/6}`, the exponent taken from
  :func:`~granular_graph.symbolic.waves.wave_relations`.  The results are the
  seed's Eqs. Ts, Tc, Tr (:func:`seed_forms`).
* :func:`general_split` and :func:`general_merge` solve the impulse equations of
  a k-way junction with branches at any signed bends and of any masses; the
  closed forms :func:`split_velocity_ratio` and :func:`merge_velocity_ratio`
  and the merge's impulses are **the spec** of the junction coefficients.
  :mod:`granular_graph.coefficients` evaluates the same closed forms in plain
  floats at compile time (``split_velocity_ratios``, ``merge_velocity_ratio``,
  ``merge_impulses``, ``log_split_coefficients``, ``log_merge_coefficient``, the
  seed's ``split``/``corner``/``recombine``), and
  ``tests/test_symbolic.py::test_numeric_junctions_follow_the_symbolic_closed_forms``
  pins them to these to 1e-12 over bends, k-way splits, asymmetric and
  mixed-bead junctions.  Their modelling assumptions are the
  :data:`SPLIT_ASSUMPTION` and :data:`MERGE_ASSUMPTION` texts.
* :func:`split_coefficients`, :func:`corner_coefficient`,
  :func:`merge_coefficient` and :func:`merge_amplitude` give amplitude ratios
  of concrete junctions (sympy angles; optional beads as ``(mass, prefactor)``
  pairs of sympy expressions, for chains of different beads).

Examples
--------
>>> from granular_graph.symbolic.symbols import ALPHA
>>> coefficients()["T_C"]
cos(alpha)**(6/5)
>>> split_coefficients([ALPHA, -ALPHA])[0] == coefficients()["T_S"]
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import sympy as sp

from .symbols import ALPHA
from .waves import wave_relations

__all__ = [
    "SPLIT_ASSUMPTION",
    "MERGE_ASSUMPTION",
    "Derivation",
    "GeneralDerivation",
    "seed_derivations",
    "seed_forms",
    "coefficients",
    "amplitude_exponent",
    "general_split",
    "general_merge",
    "split_velocity_ratio",
    "merge_velocity_ratio",
    "split_coefficients",
    "corner_coefficient",
    "merge_coefficient",
    "merge_amplitude",
    "cos_form",
]

SPLIT_ASSUMPTION = (
    "The incident quasi-particle is free in the plane during the collision and every branch's "
    "quasi-particle is pushed along its own branch (the line of centres); contacts are frictionless "
    "and elastic (restitution 1 at every contact at once). What the incident keeps goes into the "
    "reflected wave: across one branch this is the seed's corner, which keeps V_i sin(alpha)."
)
MERGE_ASSUMPTION = (
    "Every incident quasi-particle moves along its own chain before and after the collision (the "
    "seed's 'physical constraint imposed by the supporting channel system'); the transmitted one moves "
    "along the outgoing chain, whose channel takes any transverse momentum (none for a symmetric "
    "merge); contacts are frictionless and elastic (restitution 1 at every contact at once)."
)
_ROOT_REASON = (
    "Both conservation laws also hold for V_t = 0, the state before the collision; the quasi-particles "
    "cannot pass through one another, so the physical root is the one that transmits (V_t > 0 for "
    "0 <= alpha < pi/2)."
)


@dataclass(frozen=True)
class Derivation:
    """One of the seed's collisions, solved.

    Attributes
    ----------
    name : str
        ``"T_S"``, ``"T_C"`` or ``"T_M"``.
    assumption : str
        The modelling assumption, in words (the seed's).
    unknowns : tuple of Symbol
    equations : tuple of Eq
    roots : tuple of dict
        Every solution :func:`sympy.solve` returns.
    root : dict
        The physical one; ``reason`` says why.
    reason : str
    velocity_ratio : Expr
        :math:`V_t/V_i`.
    coefficient : Expr
        :math:`F_t/F_i = (V_t/V_i)^{6/5}`, in ``alpha``.
    """

    name: str
    assumption: str
    unknowns: tuple
    equations: tuple
    roots: tuple
    root: dict
    reason: str
    velocity_ratio: sp.Expr
    coefficient: sp.Expr


@dataclass(frozen=True)
class GeneralDerivation:
    """A k-way junction's impulse equations, solved.

    Attributes
    ----------
    name : str
        ``"split"`` or ``"merge"``.
    k : int
    assumption : str
    symbols : dict
        ``theta`` (signed bends), ``mass`` (mass ratios), and for a merge ``V``
        (incident velocities); tuples of Symbols.
    unknowns : tuple of Symbol
        The impulses (and, for a merge, V_t).
    equations : tuple of Eq
    solution : dict
    velocity_ratios : tuple of Expr
        The solution's transmitted velocities (over V_i for a split, V_t for a merge).
    closed_forms : tuple of Expr
        :func:`split_velocity_ratio` / :func:`merge_velocity_ratio` at the same symbols.
    energy_change, momentum_change : Expr
        Kinetic energy and momentum after minus before, from the solution
        (simplify to 0).
    """

    name: str
    k: int
    assumption: str
    symbols: dict
    unknowns: tuple
    equations: tuple
    solution: dict
    velocity_ratios: tuple
    closed_forms: tuple
    energy_change: sp.Expr
    momentum_change: tuple


def amplitude_exponent() -> sp.Rational:
    """6/5: the power that maps a V_eff ratio to an amplitude ratio (1 / the derived 5/6).

    Examples
    --------
    >>> amplitude_exponent()
    6/5
    """
    return wave_relations().amplitude_exponent


@lru_cache(maxsize=None)
def seed_derivations() -> dict:
    """The seed's three collisions, solved: ``{"T_S", "T_C", "T_M"} -> Derivation``.

    Examples
    --------
    >>> d = seed_derivations()["T_M"]
    >>> len(d.roots), d.velocity_ratio
    (2, 4*cos(alpha)/(2*cos(alpha)**2 + 1))
    """
    a = ALPHA
    m = sp.Symbol("m_eff", positive=True)
    vi, vr, vt, ux, uy = sp.symbols("V_i V_r V_t U_x U_y")
    c, s = sp.cos(a), sp.sin(a)
    problems = {
        "T_S": (
            "Split (Ngo et al.): one incident quasi-particle along x hits two at rest in branches at "
            "+-alpha; by symmetry it goes on along x with V_r, each branch's with V_t along its branch.",
            (vr, vt),
            (sp.Eq(m * vi, m * vr + 2 * m * vt * c), sp.Eq(m * vi**2 / 2, m * vr**2 / 2 + 2 * m * vt**2 / 2)),
        ),
        "T_C": (
            "Corner: the incident quasi-particle, free in the plane, hits one at rest in the branch at "
            "alpha, which moves along its branch; the incident keeps (U_x, U_y), which is reflected.",
            (ux, uy, vt),
            (sp.Eq(m * vi, m * ux + m * vt * c), sp.Eq(0, m * uy + m * vt * s),
             sp.Eq(m * vi**2 / 2, m * (ux**2 + uy**2) / 2 + m * vt**2 / 2)),
        ),
        "T_M": (
            "Recombination: two incident quasi-particles at +-alpha, each moving along its own chain "
            "before (V_i) and after (V_r) the collision, hit one at rest in the outgoing chain; momentum "
            "along x (y cancels by symmetry) and energy.",
            (vr, vt),
            (sp.Eq(2 * m * vi * c, 2 * m * vr * c + m * vt),
             sp.Eq(2 * m * vi**2 / 2, 2 * m * vr**2 / 2 + m * vt**2 / 2)),
        ),
    }
    out = {}
    for name, (assumption, unknowns, eqs) in problems.items():
        roots = sp.solve(eqs, unknowns, dict=True)
        # Order roots deterministically: the trivial one first.
        roots = sorted(roots, key=lambda r: (sp.simplify(r[vt]) != 0, sp.default_sort_key(r[vt])))
        physical = [r for r in roots if sp.simplify(r[vt]) != 0]
        if len(physical) != 1:  # pragma: no cover - the algebra above has exactly one
            raise RuntimeError(f"{name}: expected one transmitting root, got {physical}")
        ratio = sp.factor(sp.cancel(physical[0][vt] / vi))
        out[name] = Derivation(name, assumption, unknowns, eqs, tuple(roots), physical[0], _ROOT_REASON,
                               ratio, ratio ** amplitude_exponent())
    return out


def seed_forms() -> dict:
    """The seed's printed Eqs. Ts, Tc, Tr, typed from the paper as references.

    Examples
    --------
    >>> seed_forms()["T_S"]   # sympy takes the factor 2**(6/5) out of the power
    2*2**(1/5)*(cos(alpha)/(2*cos(alpha)**2 + 1))**(6/5)
    """
    # The exponent as the seed prints it: a transcription to compare with, not a derivation.
    c, e = sp.cos(ALPHA), sp.Rational(6, 5)
    return {"T_S": (2 * c / (2 * c**2 + 1)) ** e, "T_C": c**e, "T_M": (4 * c / (2 * c**2 + 1)) ** e}


def coefficients() -> dict:
    """The derived T_S, T_C, T_M as expressions in ``alpha`` (radians)."""
    return {name: d.coefficient for name, d in seed_derivations().items()}


# --- general junctions -------------------------------------------------------------------------


def split_velocity_ratio(theta: Sequence, mass: Sequence, j: int) -> sp.Expr:
    r"""Closed form of V_j/V_i of branch ``j`` of a k-way split.

    .. math:: \frac{V_j}{V_i} = \frac{2\left[\cos\theta_j + \sum_k \mu_k\sin\theta_k
              \sin(\theta_k-\theta_j)\right]}{1 + \sum_k\mu_k + \sum_{k<l}\mu_k\mu_l
              \sin^2(\theta_k-\theta_l)}

    (the push-through identity :math:`(I + GM)^{-1}N = N(I_2 + N^TMN)^{-1}` on the
    Gram matrix of the k branch directions, and Lagrange's identity for the 2x2
    determinant).

    Examples
    --------
    >>> a = ALPHA
    >>> sp.simplify(split_velocity_ratio([a], [1], 0))
    cos(alpha)
    """
    k = len(theta)
    num = sp.cos(theta[j]) + sum(mass[q] * sp.sin(theta[q]) * sp.sin(theta[q] - theta[j]) for q in range(k) if q != j)
    den = 1 + sum(mass) + sum(mass[q] * mass[r] * sp.sin(theta[q] - theta[r]) ** 2
                              for q in range(k) for r in range(q + 1, k))
    return 2 * num / den


def merge_velocity_ratio(theta: Sequence, mass: Sequence, velocity: Sequence) -> sp.Expr:
    r"""Closed form of V_t of a k-way merge: :math:`2\sum_j\nu_j\cos\theta_j V_j / (1 + \sum_j\nu_j\cos^2\theta_j)`.

    Examples
    --------
    >>> a = ALPHA
    >>> merge_velocity_ratio([a, -a], [1, 1], [1, 1])
    4*cos(alpha)/(2*cos(alpha)**2 + 1)
    """
    num = sum(n * sp.cos(t) * v for n, t, v in zip(mass, theta, velocity))
    return 2 * num / (1 + sum(n * sp.cos(t) ** 2 for n, t in zip(mass, theta)))


@lru_cache(maxsize=None)
def general_split(k: int) -> GeneralDerivation:
    """Solve the impulse equations of a k-way split (k = 1: a corner).

    Units: incident mass 1 and velocity (1, 0); ``mu_j`` is branch j's mass
    over the incident's; ``J_j`` the impulse on branch j's quasi-particle.

    Examples
    --------
    >>> d = general_split(1)
    >>> sp.simplify(d.velocity_ratios[0] - d.closed_forms[0])
    0
    """
    th = sp.symbols(f"theta_1:{k + 1}", real=True)
    mu = sp.symbols(f"mu_1:{k + 1}", positive=True)
    J = sp.symbols(f"J_1:{k + 1}", real=True)
    x = sp.Matrix([1, 0])
    n = [sp.Matrix([sp.cos(t), sp.sin(t)]) for t in th]
    U = x - sum((Jj * nj for Jj, nj in zip(J, n)), sp.zeros(2, 1))
    V = [Jj / m for Jj, m in zip(J, mu)]
    eqs = tuple(sp.Eq(V[j] - U.dot(n[j]), x.dot(n[j])) for j in range(k))
    (sol,) = sp.solve(eqs, J, dict=True)
    ratios = tuple(sp.cancel(sol[J[j]] / mu[j]) for j in range(k))
    closed = tuple(split_velocity_ratio(th, mu, j) for j in range(k))
    Us = U.subs(sol)
    energy = sp.simplify(Us.dot(Us) + sum(m * r**2 for m, r in zip(mu, ratios)) - 1)
    momentum = tuple(sp.simplify(c) for c in (Us + sum((m * r * nj for m, r, nj in zip(mu, ratios, n)),
                                                        sp.zeros(2, 1)) - x))
    return GeneralDerivation("split", k, SPLIT_ASSUMPTION, {"theta": th, "mass": mu}, J, eqs, sol,
                             ratios, closed, energy, momentum)


@lru_cache(maxsize=None)
def general_merge(k: int) -> GeneralDerivation:
    """Solve the impulse equations of k pulses recombining at a merge.

    Units: transmitted mass 1; ``nu_j`` is chain j's mass over the transmitted
    one's, ``V_j`` its incident velocity, ``J_j`` its impulse on the transmitted
    quasi-particle (along chain j, whose component along the outgoing chain moves it).

    Examples
    --------
    >>> d = general_merge(2)
    >>> sp.simplify(d.velocity_ratios[0] - d.closed_forms[0]), d.energy_change
    (0, 0)
    """
    th = sp.symbols(f"theta_1:{k + 1}", real=True)
    nu = sp.symbols(f"nu_1:{k + 1}", positive=True)
    V = sp.symbols(f"V_1:{k + 1}", positive=True)
    J = sp.symbols(f"J_1:{k + 1}", real=True)
    vt = sp.Symbol("V_t")
    U = [v - Jj / m for v, Jj, m in zip(V, J, nu)]
    eqs = tuple(sp.Eq(vt * sp.cos(t) - u, v) for t, u, v in zip(th, U, V)) + (
        sp.Eq(vt, sum(Jj * sp.cos(t) for Jj, t in zip(J, th))),)
    (sol,) = sp.solve(eqs, J + (vt,), dict=True)
    ratio = sp.factor(sp.cancel(sol[vt]))
    closed = merge_velocity_ratio(th, nu, V)
    Us = [u.subs(sol) for u in U]
    energy = sp.simplify(sum(m * u**2 for m, u in zip(nu, Us)) + ratio**2 - sum(m * v**2 for m, v in zip(nu, V)))
    momentum = (sp.simplify(sum(m * u * sp.cos(t) for m, u, t in zip(nu, Us, th)) + ratio
                            - sum(m * v * sp.cos(t) for m, v, t in zip(nu, V, th))),)
    return GeneralDerivation("merge", k, MERGE_ASSUMPTION, {"theta": th, "mass": nu, "V": V}, J + (vt,),
                             eqs, sol, (ratio,), (closed,), energy, momentum)


def cos_form(expr: sp.Expr) -> sp.Expr:
    """``expr`` with multiple angles expanded and even powers of sines written in cosines, factored.

    The canonical form of the coefficients, so that a symmetric junction's
    coefficient is *identical* (not merely equal) to the seed's.

    Examples
    --------
    >>> cos_form(sp.sin(ALPHA) ** 2 + sp.cos(2 * ALPHA))
    cos(alpha)**2
    """
    expr = sp.expand_trig(expr)
    for x in sorted(expr.free_symbols, key=sp.default_sort_key):
        sin_x, cos_x = sp.sin(x), sp.cos(x)
        expr = expr.replace(lambda e: e.is_Pow and e.base == sin_x and e.exp.is_even,
                            lambda e: (1 - cos_x**2) ** (e.exp / 2))
    return sp.factor(sp.cancel(expr))


def split_coefficients(angles: Sequence, *, incoming=None, outgoing=None) -> tuple:
    """Amplitude ratio of every branch of a split, in the given (signed) angles.

    Parameters
    ----------
    angles : sequence of sympy expressions
        Signed bends of the branches (rad).
    incoming : (mass, prefactor), optional
        Of the incoming chain's bead kind (sympy expressions).
    outgoing : sequence of (mass, prefactor), optional
        Of every branch.  Without beads, one bead kind (they cancel).

    Examples
    --------
    >>> split_coefficients([ALPHA])[0] == coefficients()["T_C"]
    True
    """
    e = amplitude_exponent()
    k = len(angles)
    if incoming is None and outgoing is None:
        mu, scale = [1] * k, [1] * k
    else:
        m_i, a_i = incoming
        mu = [m / m_i for m, _ in outgoing]
        scale = [a_i / a for _, a in outgoing]
    out = []
    for j in range(k):
        out.append((cos_form(split_velocity_ratio(angles, mu, j)) * scale[j]) ** e)
    return tuple(out)


def corner_coefficient(angle, *, incoming=None, outgoing=None) -> sp.Expr:
    """Amplitude ratio of a corner (a one-branch split), between beads if given.

    Examples
    --------
    >>> m0, m1, a0, a1 = sp.symbols("m_0 m_1 A_0 A_1")
    >>> corner_coefficient(ALPHA, incoming=(m0, a0), outgoing=(m1, a1))
    2*2**(1/5)*(A_0*m_0*cos(alpha)/(A_1*(m_0 + m_1)))**(6/5)
    """
    if incoming is None and outgoing is None:
        return split_coefficients([angle])[0]
    m_i, a_i = incoming
    m_t, a_t = outgoing
    # One branch: the closed form's sums reduce to cos(theta) / (1 + mu) exactly.
    return sp.factor(2 * sp.cos(angle) / (1 + m_t / m_i) * a_i / a_t) ** amplitude_exponent()


def merge_coefficient(angles: Sequence, *, incoming=None, outgoing=None) -> sp.Expr:
    """Amplitude ratio of k equal, simultaneous pulses recombining (all chains taking part).

    Examples
    --------
    >>> merge_coefficient([ALPHA, -ALPHA]) == coefficients()["T_M"]
    True
    """
    e = amplitude_exponent()
    k = len(angles)
    if incoming is None and outgoing is None:
        return cos_form(merge_velocity_ratio(angles, [1] * k, [1] * k)) ** e
    m_t, a_t = outgoing
    nu = [m / m_t for m, _ in incoming]
    return (merge_velocity_ratio(angles, nu, [a for _, a in incoming]) / a_t) ** e


def merge_amplitude(amplitudes: Sequence, angles: Sequence, *, incoming=None, outgoing=None) -> sp.Expr:
    """Transmitted amplitude of k simultaneous pulses of amplitudes ``amplitudes`` (need not be equal).

    Each V_j = A_j F_j^(5/6); at equal amplitudes this is F times
    :func:`merge_coefficient`, with no ratio to cancel (so no 0/0 as F -> 0).

    Examples
    --------
    >>> F = sp.Symbol("F", positive=True)
    >>> sp.simplify(merge_amplitude([F, F], [ALPHA, -ALPHA]) / F - merge_coefficient([ALPHA, -ALPHA]))
    0
    """
    e = amplitude_exponent()
    k = len(angles)
    if incoming is None and outgoing is None:
        nu, a, a_t = [1] * k, [1] * k, 1
    else:
        m_t, a_t = outgoing
        nu = [m / m_t for m, _ in incoming]
        a = [pa for _, pa in incoming]
    v = [aj * Fj ** (1 / e) for aj, Fj in zip(a, amplitudes)]
    return (merge_velocity_ratio(angles, nu, v) / a_t) ** e
