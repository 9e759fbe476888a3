"""Render ``docs/theory.md`` from the derivations themselves.

Contract
--------
:func:`render_theory` returns the whole document as a string: every formula in
it is printed (``sympy.latex``) from the objects the derivation computed, every
"simplifies to 0" is the result of ``sympy.simplify`` at rendering time, and
every number is evaluated from the derived expressions.  Run::

    python -m granular_graph.symbolic.theory            # rewrite docs/theory.md
    python -m granular_graph.symbolic.theory --check    # exit 1 if it is out of date

``tests/test_symbolic_theory.py`` regenerates it and fails if the file differs.
"""

from __future__ import annotations

import argparse
import math
import sys
from functools import lru_cache
from pathlib import Path

import sympy as sp

from ..solitary import M_EFF_RATIO, PARTICLE_TO_CONTACT, V_EFF_RATIO
from . import collisions as col
from .laws import EXIT_INDEX, LEVELS, PER_LEVEL_WORD, network_laws, seed_law_forms
from .symbols import ALPHA
from .waves import wave_relations

__all__ = ["render_theory", "main", "THEORY_PATH"]

THEORY_PATH = Path(__file__).resolve().parents[2] / "docs" / "theory.md"


def _tex(expr) -> str:
    return sp.latex(expr)


def _frac(r) -> str:
    """A derived rational exponent as ``p/q`` (inline, as the seed writes exponents)."""
    r = sp.Rational(r)
    return str(r.p) if r.q == 1 else f"{r.p}/{r.q}"


def _block(*exprs) -> str:
    return "\n".join(f"$$ {e} $$\n" for e in exprs)


def _num(expr, deg: float) -> str:
    return f"{float(expr.subs(ALPHA, math.radians(deg))):.10g}"


def _zero(expr) -> str:
    value = sp.simplify(expr)
    return "0" if value == 0 else f"**{value} (not 0!)**"


def _waves() -> list:
    w = wave_relations()
    S = w.symbols
    out = ["## 1. From a solitary wave to a quasi-particle", ""]
    out.append(
        "The inputs are Nesterenko's long-wave solution as `granular_graph/solitary.py` states it: the strain "
        "profile over one hump $s \\in [-\\pi/2, \\pi/2]$ (with $s = \\sqrt{10}\\,x/(5D)$), the speed, and the "
        f"peak contact force, with $c^2 = K D^{{{_frac(w.contact_exponent + 1)}}}/m$ and the measured ratio "
        f"$p = F/F_m$ of the particle force to the peak contact force of the exact discrete wave ($p = {PARTICLE_TO_CONTACT}$):"
    )
    out.append("")
    out.append(_block(f"\\xi = {_tex(w.profile)}", f"V_s = {_tex(w.speed)}", f"F_m = {_tex(w.contact_force)}"))
    out.append(
        "Bead velocities are $v = V_s\\xi$. Summing over the beads of the hump ($dx/D$ beads per unit "
        "length) gives the momentum, the kinetic energy and the Hertz potential energy "
        f"$\\int_0^{{D\\xi}} K\\delta^{{{_frac(w.contact_exponent)}}}d\\delta$ per contact:"
    )
    out.append("")
    out.append(_block(f"P = {_tex(w.momentum)}", f"E_k = {_tex(w.kinetic_energy)}",
                      f"E_p = {_tex(sp.simplify(w.potential_energy))}"))
    out.append(
        "The quasi-particle that carries the same momentum and energy has $m_{eff} = P^2/2E$ and "
        "$V_{eff} = 2E/P$:"
    )
    out.append("")
    out.append(_block(
        f"\\frac{{m_{{eff}}}}{{m}} = {_tex(w.m_eff_ratio)} = {float(w.m_eff_ratio):.6f}",
        f"\\frac{{V_{{eff}}}}{{v_m}} = {_tex(w.v_eff_ratio)} = {float(w.v_eff_ratio):.6f}",
    ))
    out.append(
        f"(`solitary.M_EFF_RATIO` = {M_EFF_RATIO:.6f} and `V_EFF_RATIO` = {V_EFF_RATIO:.6f}; the seed "
        "rounds them to 1.345 and 1.385.) Solving $F = pF_m$ for the strain and substituting:"
    )
    out.append("")
    out.append(_block(f"\\xi_m = {_tex(w.strain)}", f"V_{{eff}} = {_tex(w.effective_velocity)}",
                      f"\\frac{{d\\log V_{{eff}}}}{{d\\log F}} = {_tex(w.exponent)}"))
    out.append(
        f"So $V_{{eff}} = A\\,F^{{{_tex(w.exponent)}}}$ and a velocity ratio maps to an amplitude ratio as "
        f"$F_t/F_i = \\left(\\frac{{V_t}}{{V_i}}\\frac{{A_i}}{{A_t}}\\right)^{{{_tex(1 / w.exponent)}}}$ "
        "(the prefactors cancel between chains of one bead kind). **The seed's text writes "
        "$V_t/V_i = (F_t/F_i)^{6/5}$, which is inverted**; its final coefficients use the right direction. "
        "For a bead kind of density $\\rho$, reduced modulus $E_r = E/(1-\\nu^2)$ and diameter $D$ "
        "(with the seed's Hertz stiffness for two equal beads):"
    )
    out.append("")
    out.append(_block(f"K = {_tex(w.stiffness)}", f"c = {_tex(w.sound_constant)}", f"m = {_tex(w.mass)}",
                      f"A = {_tex(w.prefactor_material)}"))
    diff = (w.seed_effective_velocity.subs(S["V_s"], w.speed) - w.v_eff_ratio * w.peak_velocity).subs(
        S["c"], w.sound_constant)
    out.append(
        "The seed's $V_{eff} = 1.385\\,(\\sqrt5/2)^4\\left(\\frac{\\pi\\rho(1-\\nu^2)}{2E}\\right)^2 V_s^5$ is "
        f"this $V_{{eff}}$ with 133/96 rounded to 1.385 (difference with 133/96: {_zero(diff)}). The pulse "
        f"energy $E = m_{{eff}}V_{{eff}}^2/2$ grows as $F^{{{_tex(w.energy_exponent)}}}$, so a coefficient's "
        f"energy fraction is $T^{{{_tex(w.energy_exponent)}}}$."
    )
    out.append("")
    return out


def _seed() -> list:
    out = ["## 2. The seed's three junctions, from their collisions", ""]
    out.append(
        "Each junction is a collision of hard spheres of mass $m_{eff}$ (one bead kind). "
        f"{col._ROOT_REASON}"
    )
    out.append("")
    seed = col.seed_forms()
    titles = {"T_S": "Split into two branches at $\\pm\\alpha$ (seed Eq. Ts)",
              "T_C": "Corner of bend $\\alpha$ (seed Eq. Tc)",
              "T_M": "Recombination of two equal pulses at $\\pm\\alpha$ (seed Eq. Tr)"}
    for name, d in col.seed_derivations().items():
        out.append(f"### {titles[name]}")
        out.append("")
        out.append(d.assumption)
        out.append("")
        out.append(_block(*[_tex(eq) for eq in d.equations]))
        roots = "; ".join("$" + ", ".join(f"{_tex(k)} = {_tex(v)}" for k, v in r.items()) + "$" for r in d.roots)
        out.append(f"Roots: {roots}. The physical root transmits:")
        out.append("")
        out.append(_block(f"\\frac{{V_t}}{{V_i}} = {_tex(d.velocity_ratio)}",
                          f"{name} = \\left(\\frac{{V_t}}{{V_i}}\\right)^{{{_frac(col.amplitude_exponent())}}} = {_tex(d.coefficient)}"))
        out.append(
            f"The seed's form ${_tex(seed[name])}$ minus the derived one simplifies to {_zero(d.coefficient - seed[name])}. "
            f"At 30, 35, 45 degrees: {_num(d.coefficient, 30)}, {_num(d.coefficient, 35)}, {_num(d.coefficient, 45)}."
        )
        out.append("")
    return out


def _general() -> list:
    a = ALPHA
    out = ["## 3. General junctions: asymmetric, k-way, mixed beads", ""]
    out.append("### Split (and corner) of k branches")
    out.append("")
    out.append(f"**Assumption.** {col.SPLIT_ASSUMPTION}")
    out.append("")
    d = col.general_split(2)
    mu = d.symbols["mass"]
    out.append(
        "In units of the incident's mass and velocity $(1, 0)$, with branch $j$ at signed bend $\\theta_j$, "
        "mass ratio $\\mu_j = m_j/m_i$ and impulse $J_j$ (so $V_j = J_j/\\mu_j$ and the incident keeps "
        "$U = \\hat x - \\sum_j J_j \\hat n_j$), restitution 1 at every contact is, for two branches:"
    )
    out.append("")
    out.append(_block(*[_tex(eq) for eq in d.equations]))
    out.append(
        "The linear system has one solution (the restitution conditions exclude the trivial root); it conserves "
        f"energy (after minus before: {_tex(d.energy_change)}) and both components of momentum "
        f"({_tex(d.momentum_change[0])}, {_tex(d.momentum_change[1])}). The Gram matrix of the branch directions "
        "has rank 2, so the push-through identity and Lagrange's identity give a closed form for any k, "
        "evaluated by `coefficients.split_velocity_ratios`:"
    )
    out.append("")
    out.append(_block(
        "\\frac{V_j}{V_i} = \\frac{2\\left[\\cos\\theta_j + \\sum_k \\mu_k\\sin\\theta_k\\sin(\\theta_k-\\theta_j)"
        "\\right]}{1 + \\sum_k\\mu_k + \\sum_{k<l}\\mu_k\\mu_l\\sin^2(\\theta_k-\\theta_l)}"))
    closed_minus_solved = d.velocity_ratios[0] - d.closed_forms[0]
    out.append(
        f"For two branches, solved minus closed form simplifies to {_zero(closed_minus_solved.subs({mu[0]: 1, mu[1]: 1}))} "
        "at equal masses (and, with any masses, the tests check it at random points; for three branches "
        "numerically against a direct linear solve). A branch whose bracket is $\\le 0$ would receive no impulse "
        "(the incident is deflected away from it): the pass refuses such a split, naming it."
    )
    out.append("")
    m0, m1, a0, a1 = sp.symbols("m_0 m_1 A_0 A_1")
    reductions = [
        ("two branches at $\\pm\\alpha$", col.split_coefficients([a, -a])[0], "T_S"),
        ("one branch at $\\alpha$", col.split_coefficients([a])[0], "T_C"),
        ("a corner between two beads of one kind", col.corner_coefficient(a, incoming=(m0, a0), outgoing=(m0, a0)),
         "T_C"),
    ]
    out.append("Reductions (derived minus the seed's form, simplified):")
    out.append("")
    seed = col.seed_forms()
    for what, expr, name in reductions:
        out.append(f"- {what}: ${_tex(expr)}$, minus ${name}$: {_zero(expr - seed[name])}")
    out.append("")
    out.append("Examples beyond the seed: a symmetric three-way split at $(\\alpha, 0, -\\alpha)$ gives")
    out.append("")
    three = col.split_coefficients([a, 0, -a])
    out.append(_block(f"T_{{side}} = {_tex(three[0])}", f"T_{{middle}} = {_tex(three[1])}"))
    out.append("and a corner from a chain of bead kind 0 into one of kind 1:")
    out.append("")
    out.append(_block(f"T = {_tex(col.corner_coefficient(a, incoming=(m0, a0), outgoing=(m1, a1)))}"))
    out.append("### Merge of k chains")
    out.append("")
    out.append(f"**Assumption.** {col.MERGE_ASSUMPTION}")
    out.append("")
    d = col.general_merge(2)
    out.append(
        "In units of the transmitted mass, with chain $j$ at bend $\\theta_j$, mass ratio $\\nu_j = m_j/m_t$, "
        "incident velocity $V_j$ and impulse $J_j$ on the transmitted quasi-particle (incident $j$ keeps "
        "$V_j - J_j/\\nu_j$ along its chain), for two chains:"
    )
    out.append("")
    out.append(_block(*[_tex(eq) for eq in d.equations]))
    out.append(
        f"Solution: $V_t = {_tex(d.velocity_ratios[0])}$; it conserves energy ({_tex(d.energy_change)}) and "
        f"momentum along the outgoing chain ({_tex(d.momentum_change[0])}); solved minus closed form: "
        f"{_zero(d.velocity_ratios[0] - d.closed_forms[0])}. For any k:"
    )
    out.append("")
    out.append(_block("V_t = \\frac{2\\sum_j\\nu_j\\cos\\theta_j V_j}{1 + \\sum_j\\nu_j\\cos^2\\theta_j}"))
    F = sp.Symbol("F", positive=True)
    F1, F2 = sp.symbols("F_1 F_2", positive=True)
    out.append(
        f"With $V_j = A_j F_j^{{{_frac(col.amplitude_exponent() ** -1)}}}$, pulses of unequal amplitudes $F_1, F_2$ would give "
        f"$F_t = {_tex(col.merge_amplitude([F1, F2], [a, -a]))}$; at equal amplitudes this is "
        f"$F\\,T_M$ exactly (difference: {_zero(col.merge_amplitude([F, F], [a, -a]) - F * seed['T_M'])}), with "
        "no ratio to cancel. The pass recombines only pulses that are equal (`amplitude_rtol`) and coincide "
        "(`merge_window`), as the seed does; a chain whose impulse $m_j(2V_j - V_t\\cos\\theta_j)$ would be "
        "$\\le 0$ takes no part. Reductions:"
    )
    out.append("")
    for what, expr, name in [
        ("two chains at $\\pm\\alpha$", col.merge_coefficient([a, -a]), "T_M"),
        ("two chains of one bead kind given as beads",
         col.merge_coefficient([a, -a], incoming=[(m0, a0), (m0, a0)], outgoing=(m0, a0)), "T_M"),
    ]:
        out.append(f"- {what}: ${_tex(expr)}$, minus ${name}$: {_zero(expr - seed[name])}")
    out.append(f"- three chains at $(\\alpha, 0, -\\alpha)$: ${_tex(col.merge_coefficient([a, 0, -a]))}$")
    out.append("")
    out.append(
        "The junction bead's own material does not enter: a quasi-particle spans about five beads of its "
        "chain. A pulse that meets no partner at a merge goes on as through a corner of its own bend (the "
        "seed's corner fallback), not as a one-chain merge."
    )
    out.append("")
    return out


def _laws() -> list:
    laws = network_laws()
    seed = seed_law_forms()
    out = ["## 4. Network laws of the paper network", ""]
    words = {k: " ".join(f"{_tex(s)}^{{{_tex(e)}}}" for s, e in v.items()) for k, v in laws.per_level.items()}
    word = " ".join(f"{_tex(s)}^{{{_tex(e)}}}" for s, e in PER_LEVEL_WORD.items())
    out.append(
        f"The path structure is the seed's Eq. F(r), stated in `symbolic/laws.py`: per level, the leading pulse "
        f"to the exit at distance $r \\ge 0$ from the middle axis gets ${word}$ (one split per level; along the "
        "middle axis a recombination every other level and a corner at the others; one exit outwards trades a "
        "recombination for a corner). `tests/test_symbolic.py` checks that the leading pass produces exactly "
        "these words on the paper network (the per-exit forms of section 5 show them too). Per level, the "
        f"middle exit's pulse gets ${words['middle']}$, the side exit's ${words['side']}$, and one unit of "
        f"$y = N r$ towards the side multiplies the amplitude by ${words['lateral']}$. Substituting the derived "
        "coefficients:"
    )
    out.append("")
    out.append(_block(f"T_{{middle}} = {_tex(laws.t_middle)}", f"T_{{side}} = {_tex(laws.t_side)}",
                      f"N_0 = -\\frac{{1}}{{\\log T_{{middle}}}} = {_tex(laws.n0)}",
                      f"\\xi_0 = \\frac{{1}}{{\\log(T_M/T_C)}} = {_tex(laws.xi0)}"))
    out.append(
        f"The seed's $N_0^{{th}} = {_tex(seed['n0'])}$ and $\\xi_0^{{th}} = {_tex(seed['xi0'])}$ minus these "
        f"simplify to {_zero(sp.expand_log(laws.n0 - seed['n0'], force=True))} and "
        f"{_zero(sp.expand_log(laws.xi0 - seed['xi0'], force=True))}. At 35 degrees $N_0$ = {_num(laws.n0, 35)} "
        f"and $\\xi_0$ = {_num(laws.xi0, 35)}: **the seed prints 1.57 for $\\xi_0$, a slip** (its own formula "
        "gives 1.557; its Table also has 2.88 for $N_0$)."
    )
    out.append("")
    e = _frac(wave_relations().energy_exponent)
    out.append(_block(f"T^E_{{middle}} = T_{{middle}}^{{{e}}} = {_tex(laws.te_middle)}",
                      f"T^E_{{side}} = T_{{side}}^{{{e}}} = {_tex(laws.te_side)}"))
    out.append(
        f"equal to the seed's Eqs. TE and TEside (differences {_zero(laws.te_middle - seed['TE_middle'])} and "
        f"{_zero(laws.te_side - seed['TE_side'])}); from 30 to 45 degrees $T^E_{{middle}}$ goes from "
        f"{_num(laws.te_middle, 30)} to {_num(laws.te_middle, 45)} and $T^E_{{side}}$ from "
        f"{_num(laws.te_side, 30)} to {_num(laws.te_side, 45)}. The leading pulse's energy falls as "
        f"$E_i\\,(T^E_{{middle}})^N = E_i e^{{-N/\\ell_E}}$ with $\\ell_E = {_tex(laws.energy_decay_length)}$, "
        f"that is $\\ell_E/N_0 = {_tex(sp.simplify(laws.energy_decay_length / laws.n0))}$: the energy decay "
        "length is $3N_0/5$ (the seed's equation for $E^t(N)$ writes $e^{-N/N_0}$, the amplitude's length; "
        "its relation $N_0 = -5/(3\\log T^E)$ is right)."
    )
    out.append("")
    n = sp.Symbol("n", positive=True, integer=True)
    even = sp.combsimp(laws.static_max.subs(LEVELS, 2 * n) - seed["static_max_even"].subs(LEVELS, 2 * n))
    odd = sp.combsimp(laws.static_max.subs(LEVELS, 2 * n + 1) - seed["static_max_odd"].subs(LEVELS, 2 * n + 1))
    j = EXIT_INDEX
    pascal = sp.simplify(sp.combsimp((laws.static_exit.subs(LEVELS, LEVELS + 1)
                                      - (laws.static_exit.subs(j, j - 1) + laws.static_exit) / 2).rewrite(sp.factorial)))
    out.append(
        "Static even split (seed Eq. static): a static load shared equally at every split and summed at every "
        "merge (`laws.static_forces`) reaches exit $j$ of level $N$ as"
    )
    out.append("")
    out.append(_block(f"\\frac{{F_j}}{{F_i}} = {_tex(laws.static_exit)}, \\qquad "
                      f"\\frac{{F_{{max}}}}{{F_i}} = {_tex(laws.static_max)}, \\qquad "
                      f"\\frac{{F_{{side}}}}{{F_i}} = {_tex(laws.static_side)}"))
    vals = ", ".join(f"{float(laws.static_max.subs(LEVELS, k)):.6g}" for k in range(1, 7))
    out.append(
        f"(Pascal's rule $F_{{N+1,j}} = (F_{{N,j-1}} + F_{{N,j}})/2$ holds: {_zero(pascal)}). Minus the seed's "
        f"even and odd forms: {_zero(even)} and {_zero(odd)}. For N = 1..6: {vals}; for N = 40: "
        f"{float(laws.static_max.subs(LEVELS, 40)):.10g}."
    )
    out.append("")
    return out


def _exits() -> list:
    from ..topologies import paper_network
    from .exits import exit_forms

    forms = exit_forms(paper_network(4, alpha_deg=35.0))
    out = ["## 5. Per-exit closed forms", ""]
    out.append(
        "`symbolic.exit_forms(G)` reads each exit's path structure from the analytic pass (which merges "
        "recombined, with which chains) and writes its leading pulse as a monomial in the coefficients, then "
        "in the angles (and bead symbols, for mixed beads), with the interval of each angle over which the "
        "structure holds. For the paper network at level 4 (35 degrees, 6 beads per branch):"
    )
    out.append("")
    out.append("| exit | r | monomial | valid for alpha in (degrees) |")
    out.append("|---|---|---|---|")
    for f in forms.exits:
        lo, hi = f.validity["alpha"]
        out.append(f"| {f.node} | {f.r:g} | ${_tex(f.monomial)}$ | [{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] |")
    out.append("")
    out.append(
        "Every exit of the paper network of any level is the seed's "
        "$F(r) = F_i\\left[T_S T_C^{1/2+|r|} T_M^{1/2-|r|}\\right]^N$ (tested for N = 1..8), and the structure "
        "holds for every bend in (0, 90) degrees. The middle exit written out:"
    )
    out.append("")
    mid = forms.exit("exit.2")
    out.append(_block(f"F_{{middle}} = {_tex(mid.amplitude)}", f"\\log F_{{middle}} = {_tex(mid.log_amplitude)}"))
    return out


def _stability() -> list:
    a = ALPHA
    log_ts = sp.expand_log(sp.log(col.coefficients()["T_S"]), force=True)
    out = ["## 6. Numerical stability", ""]
    out.append(
        "Amplitudes are evaluated as sums of logs of the coefficients, each expanded into logs of cosines and "
        f"of $1 + 2\\cos^2\\alpha \\ge 1$, e.g. $\\log T_S = {_tex(log_ts)}$: finite for every bend below 90 "
        "degrees, where the amplitudes themselves underflow; at 0 degrees nothing divides by zero "
        f"($T_S = {_num(col.coefficients()['T_S'], 0)}$, $T_M = {_num(col.coefficients()['T_M'], 0)}$, "
        "$N_0$ and $\\xi_0$ finite). A merge of exactly equal amplitudes is $F\\,T$, never a ratio of sums. "
        "The bridge to numbers is `symbolic.to_numeric(expr, args)` (lambdify with cse, a fixed argument order):"
    )
    out.append("")
    f = sp.lambdify([a], log_ts, modules="numpy", cse=True)
    near = math.pi / 2 - 1e-9
    out.append("```python")
    out.append(">>> import numpy as np, sympy")
    out.append(">>> from granular_graph.symbolic import to_numeric, coefficients, ALPHA")
    out.append(">>> log_ts = to_numeric(sympy.expand_log(sympy.log(coefficients()['T_S']), force=True), [ALPHA])")
    out.append(">>> round(float(log_ts(np.pi / 2 - 1e-9)), 6)")
    out.append(f"{round(float(f(near)), 6)}")
    out.append("")
    out.append("```")
    out.append("")
    return out


def _slips() -> list:
    return [
        "## 7. The seed's slips, corrected here", "",
        "- The text states $V_t/V_i = (F_t/F_i)^{6/5}$; since $V_{eff}\\propto F^{5/6}$ (section 1) it is "
        "$F_t/F_i = (V_t/V_i)^{6/5}$. The printed coefficients Ts, Tc, Tr are right.",
        "- $\\xi_0^{th}$ at 35 degrees is 1.5568, not the printed 1.57; $N_0^{th}$ = 2.8815 (printed 2.88).",
        "- $E^t(N) = E^i e^{-N/N_0}$ mixes the amplitude's decay level into the energy's: the energy decay "
        "length is $3N_0/5$.",
        "",
    ]


@lru_cache(maxsize=None)
def render_theory() -> str:
    """The text of ``docs/theory.md`` (a few seconds; cached, as the derivations are)."""
    head = [
        "# Theory: the derivations behind granular-graph", "",
        "Generated by `python -m granular_graph.symbolic.theory` from the derivations in "
        "`granular_graph/symbolic/`; `tests/test_symbolic_theory.py` regenerates it and fails if this file "
        "differs. Every formula is printed by sympy from the derived objects; every \"simplifies to 0\" is "
        "computed when the file is rendered. Angles are in radians, amplitudes are particle forces.", "",
    ]
    lines = head + _waves() + _seed() + _general() + _laws() + _exits() + _stability() + _slips()
    return "\n".join(lines).rstrip("\n") + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write (or ``--check``) ``docs/theory.md``; returns the exit code."""
    p = argparse.ArgumentParser(prog="python -m granular_graph.symbolic.theory", description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if the file differs from a fresh rendering")
    p.add_argument("--output", type=Path, default=THEORY_PATH)
    args = p.parse_args(argv)
    text = render_theory()
    if args.check:
        current = args.output.read_text(encoding="utf-8") if args.output.exists() else ""
        if current != text:
            print(f"{args.output} is out of date; run python -m granular_graph.symbolic.theory", file=sys.stderr)
            return 1
        return 0
    args.output.write_text(text, encoding="utf-8")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
