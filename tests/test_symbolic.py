"""Symbolic derivations: the quasi-particle, the seed's coefficients from its collisions, the general
junctions, the network laws, the numeric bridge.

Reference values are independent of the package: the seed's printed closed forms, evaluated here with
mpmath at 30 digits, textbook identities, or direct linear solves of the collision equations.
"""

import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from granular_graph import coefficients as coef
from granular_graph import solitary
from granular_graph.contact import HERTZ, ContactLaw
from granular_graph.errors import UnsupportedJunctionError
from granular_graph.materials import DEFAULT_BEAD, VEROCLEAR, Bead, Material
from granular_graph.symbolic import (
    ALPHA,
    SymbolicError,
    canonical_args,
    coefficients,
    corner_coefficient,
    general_merge,
    general_split,
    merge_amplitude,
    merge_coefficient,
    network_laws,
    seed_derivations,
    seed_forms,
    split_coefficients,
    static_forces,
    to_numeric,
    wave_relations,
)
from granular_graph.symbolic.collisions import split_velocity_ratio
from granular_graph.propagation import propagate
from granular_graph.symbolic.laws import LEVELS, exit_word, seed_law_forms
from granular_graph.symbolic.waves import prefactor_value
from granular_graph.topologies import paper_network

mp.mp.dps = 30
GLASS = Bead(Material("glass", density=2500.0, youngs_modulus=63e9, poisson_ratio=0.2), 0.006)
SOFT = Bead(VEROCLEAR, 0.003)


def seed_mp(name, deg):
    """The seed's Eqs. Ts, Tc, Tr with mpmath."""
    c = mp.cos(mp.radians(deg))
    e = mp.mpf(6) / 5
    return {"T_S": (2 * c / (2 * c**2 + 1)) ** e, "T_C": c**e, "T_M": (4 * c / (2 * c**2 + 1)) ** e}[name]


# --- the solitary wave and the quasi-particle --------------------------------------------------


def test_quasi_particle_ratios_integrated_over_the_hump_are_solitary_constants():
    w = wave_relations()
    assert w.v_eff_ratio == sp.Rational(133, 96)
    assert sp.simplify(w.m_eff_ratio - 18 * sp.sqrt(10) * sp.pi / 133) == 0
    assert float(w.m_eff_ratio) == pytest.approx(solitary.M_EFF_RATIO, rel=1e-15)
    assert float(w.v_eff_ratio) == pytest.approx(solitary.V_EFF_RATIO, rel=1e-15)
    # kinetic + potential energy of the hump: 35/128 + 63/256 of m v_m^2 (L / D) / 2 (Wallis integrals)
    xi = w.symbols["xi_m"]
    assert sp.simplify(w.energy / (w.symbols["m"] * w.peak_velocity**2) - 5 / sp.sqrt(10) * sp.pi * sp.Rational(133, 512)) == 0
    assert xi in w.energy.free_symbols


def test_v_eff_grows_as_force_to_five_sixths_and_energy_as_five_thirds():
    w = wave_relations()
    assert w.contact_exponent == sp.Rational(3, 2)
    assert (w.speed_exponent, w.exponent, w.amplitude_exponent) == (sp.Rational(1, 6), sp.Rational(5, 6), sp.Rational(6, 5))
    assert w.energy_exponent == sp.Rational(5, 3)
    # The numeric coefficients use the derived exponent: F_t/F_i = (V_t/V_i)^(6/5), not the seed text's inverse.
    a = math.radians(35.0)
    assert coef.log_corner(a) == pytest.approx(float(w.amplitude_exponent) * math.log(math.cos(a)), rel=1e-15)


# --- the numeric side follows the symbolic spec ------------------------------------------------


def test_numeric_quasi_particle_follows_the_symbolic_spec():
    w = wave_relations()
    assert solitary.M_EFF_RATIO == pytest.approx(float(w.m_eff_ratio), rel=1e-12)
    assert solitary.V_EFF_RATIO == pytest.approx(float(w.v_eff_ratio), rel=1e-12)
    s = w.symbols
    for bead in (DEFAULT_BEAD, GLASS, SOFT):
        mat = bead.material
        values = {s["rho"]: mat.density, s["E_r"]: mat.reduced_modulus, s["D"]: bead.diameter}
        assert solitary.effective_mass(bead) == pytest.approx(float((w.m_eff_ratio * w.mass).subs(values)), rel=1e-12)
        v = float(w.prefactor_material.subs({**values, s["p"]: solitary.PARTICLE_TO_CONTACT}) * 48.7**w.exponent)
        assert solitary.effective_velocity(bead, 48.7) == pytest.approx(v, rel=1e-12)
        assert solitary.amplitude_from_effective_velocity(bead, v) == pytest.approx(48.7, rel=1e-12)


@pytest.mark.parametrize("n", [HERTZ.exponent, 2.0, 3.0])
def test_contact_law_exponents_are_the_derived_ones(n):
    # contact.py states the exponents as formulas in n; the solitary-wave derivation gives them from the profile.
    law = HERTZ if n == HERTZ.exponent else ContactLaw(exponent=n)
    w = wave_relations(n)
    assert float(w.contact_exponent) == law.exponent
    assert law.speed_exponent == pytest.approx(float(w.speed_exponent), rel=1e-15)
    assert law.velocity_exponent == pytest.approx(float(w.exponent), rel=1e-15)
    assert law.amplitude_exponent == pytest.approx(float(w.amplitude_exponent), rel=1e-15)
    assert law.energy_exponent == pytest.approx(float(w.energy_exponent), rel=1e-15)
    strain = w.strain
    assert law.strain_exponent == pytest.approx(float(w.symbols["F"] * sp.diff(sp.log(strain), w.symbols["F"])), rel=1e-15)
    if law is HERTZ:
        assert (HERTZ.speed_exponent, HERTZ.velocity_exponent, HERTZ.amplitude_exponent) == (1 / 6, 5 / 6, 6 / 5)


def _mp_split(k):
    th, mu = sp.symbols(f"theta_1:{k + 1}"), sp.symbols(f"mu_1:{k + 1}")
    return sp.lambdify([th, mu], [split_velocity_ratio(th, mu, j) for j in range(k)], "mpmath")


def _one_kind_ratios(mp_ratio, angles):
    return [float(x) for x in mp_ratio[len(angles)]([mp.mpf(t) for t in angles], [mp.mpf(1)] * len(angles))]


def _junction_cases():
    """Bends (deg) of k-way splits and merges: the seed's, asymmetric, k = 1..4, both signs."""
    rng = np.random.default_rng(9)
    cases = [(a, -a) for a in (1.0, 15.0, 30.0, 35.0, 45.0, 60.0, 80.0)] + [(a,) for a in (0.0, 20.0, 35.0, 70.0)]
    cases += [(50.0, -35.0), (40.0, -10.0), (60.0, 0.0, -60.0), (35.0, 5.0, -50.0), (70.0, 25.0, -25.0, -70.0)]
    for k in (2, 3, 4):
        for _ in range(3):
            up = rng.uniform(1.0, 80.0, k - 1)
            cases.append(tuple(sorted(up, reverse=True)) + (-rng.uniform(1.0, 80.0),))
    return cases


def test_numeric_junctions_follow_the_symbolic_closed_forms():
    """coefficients.py is pinned to symbolic/collisions.py, its spec, to 1e-12 (mpmath references)."""
    mp_ratio = {k: _mp_split(k) for k in (1, 2, 3, 4)}
    rng = np.random.default_rng(6)
    # Velocity ratios of k-way splits at any bends and mass ratios.
    for k in (1, 2, 3, 4):
        for _ in range(50):
            th, mu = rng.uniform(-1.5, 1.5, k), rng.uniform(0.2, 5.0, k)
            ref = [float(x) for x in mp_ratio[k]([mp.mpf(t) for t in th], [mp.mpf(m) for m in mu])]
            assert list(coef.split_velocity_ratios(th, mu)) == pytest.approx(ref, rel=1e-12, abs=1e-14)
    # Merge velocity ratio and impulses at any bends, mass ratios and incident velocities.
    for k in (2, 3):
        d = general_merge(k)
        th, nu, vel = d.symbols["theta"], d.symbols["mass"], d.symbols["V"]
        forms = sp.lambdify([th, nu, vel], [d.closed_forms[0]] + [d.solution[j] for j in d.unknowns[:k]], "mpmath")
        for _ in range(50):
            t, n, v = rng.uniform(0.0, 1.5, k), rng.uniform(0.2, 5.0, k), rng.uniform(0.2, 5.0, k)
            ref = [float(x) for x in forms(*[[mp.mpf(x) for x in arr] for arr in (t, n, v)])]
            assert coef.merge_velocity_ratio(t, n, v) == pytest.approx(ref[0], rel=1e-12)
            assert list(coef.merge_impulses(t, n, v)) == pytest.approx(ref[1:], rel=1e-12, abs=1e-14)
    # Amplitude ratios of concrete junctions, one bead kind and mixed beads.
    pair = lambda b: (sp.Float(b.mass, 30), sp.Float(prefactor_value(b), 30))  # noqa: E731
    for q, bends in enumerate(_junction_cases()):
        angles = [math.radians(a) for a in bends]
        sym_angles = [sp.Float(a, 30) for a in angles]
        beads = [(DEFAULT_BEAD, GLASS, SOFT)[(q + j) % 3] for j in range(len(bends) + 1)]
        if min(_one_kind_ratios(mp_ratio, angles)) > 0:
            sym = split_coefficients(sym_angles)
            assert [math.exp(x) for x in coef.log_split_coefficients(angles)] == pytest.approx(
                [float(t) for t in sym], rel=1e-12)
            if q % 3 == 0:  # mixed beads (slower symbolically): every third case
                sym = split_coefficients(sym_angles, incoming=pair(beads[0]), outgoing=[pair(b) for b in beads[1:]])
                num = coef.log_split_coefficients(angles, incoming=beads[0], outgoing=beads[1:])
                assert [math.exp(x) for x in num] == pytest.approx([float(t) for t in sym], rel=1e-12)
        if len(bends) >= 2:
            mags = [abs(a) for a in angles]
            for incoming, outgoing in ((None, None), (beads[1:], beads[0])):
                try:
                    num = coef.log_merge_coefficient(mags, incoming=incoming, outgoing=outgoing)
                except UnsupportedJunctionError:
                    continue
                kw = {} if incoming is None else {"incoming": [pair(b) for b in incoming], "outgoing": pair(outgoing)}
                sym = merge_coefficient([sp.Float(a, 30) for a in mags], **kw)
                assert math.exp(num) == pytest.approx(float(sym), rel=1e-12)
    # The seed's T_S, T_C, T_M, as closed forms and as the general junctions' symmetric cases.
    ref = {name: sp.lambdify([ALPHA], expr, "mpmath") for name, expr in coefficients().items()}
    for deg in np.linspace(0.0, 89.9, 200):
        a = math.radians(deg)
        t_s, t_c, t_m = (float(ref[name](mp.mpf(a))) for name in ("T_S", "T_C", "T_M"))
        assert (coef.split(a), coef.corner(a), coef.recombine(a)) == pytest.approx((t_s, t_c, t_m), rel=1e-12)
        assert [math.exp(x) for x in coef.log_split_coefficients([a, -a])] == pytest.approx([t_s, t_s], rel=1e-12)
        assert math.exp(coef.log_corner_coefficient(a)) == pytest.approx(t_c, rel=1e-12)
        assert math.exp(coef.log_merge_coefficient([a, -a])) == pytest.approx(t_m, rel=1e-12)


def test_numeric_network_laws_follow_the_symbolic_ones():
    laws = network_laws()
    pairs = [(coef.n0, laws.n0), (coef.xi0, laws.xi0), (coef.te_middle, laws.te_middle), (coef.te_side, laws.te_side)]
    for numeric, expr in pairs:
        f = sp.lambdify([ALPHA], expr, "mpmath")
        for deg in np.linspace(1.0, 85.0, 43):
            a = math.radians(deg)
            assert numeric(a) == pytest.approx(float(f(mp.mpf(a))), rel=1e-12)


@pytest.mark.parametrize("bead", [DEFAULT_BEAD, GLASS, SOFT])
@pytest.mark.parametrize("force", [1e-3, 48.7, 5e3])
def test_derived_v_eff_of_each_bead_kind_is_solitarys_effective_velocity(bead, force):
    assert prefactor_value(bead) * force ** (5 / 6) == pytest.approx(solitary.effective_velocity(bead, force), rel=1e-12)
    assert math.log(prefactor_value(bead)) == pytest.approx(coef.log_prefactor(bead), rel=1e-13)


def test_derived_stiffness_and_sound_constant_are_the_materials_ones():
    w = wave_relations()
    s = w.symbols
    values = {s["rho"]: 7800.0, s["E_r"]: DEFAULT_BEAD.material.reduced_modulus, s["D"]: DEFAULT_BEAD.diameter}
    from granular_graph.materials import bead_bead_stiffness

    assert float(w.stiffness.subs(values)) == pytest.approx(bead_bead_stiffness(DEFAULT_BEAD, DEFAULT_BEAD), rel=1e-14)
    assert float(w.sound_constant.subs(values)) == pytest.approx(solitary.sound_constant(DEFAULT_BEAD), rel=1e-14)
    assert float(w.mass.subs(values)) == pytest.approx(DEFAULT_BEAD.mass, rel=1e-14)


def test_seeds_v_eff_formula_is_the_derived_one_with_1385_standing_for_133_over_96():
    w = wave_relations()
    s = w.symbols
    seed = w.seed_effective_velocity.subs(s["V_s"], w.speed)
    assert sp.simplify((seed - w.v_eff_ratio * w.peak_velocity).subs(s["c"], w.sound_constant)) == 0


# --- the seed's three collisions ---------------------------------------------------------------


@pytest.mark.parametrize("name", ["T_S", "T_C", "T_M"])
def test_each_seed_collision_has_a_trivial_root_and_one_that_transmits(name):
    d = seed_derivations()[name]
    vt = sp.Symbol("V_t")
    assert len(d.roots) == 2
    assert sp.simplify(d.roots[0][vt]) == 0 and d.root is d.roots[1]
    for eq in d.equations:  # the chosen root satisfies momentum and energy
        assert sp.simplify(eq.lhs.subs(d.root) - eq.rhs.subs(d.root)) == 0
    assert "cannot pass through" in d.reason


@pytest.mark.parametrize("name", ["T_S", "T_C", "T_M"])
def test_derived_coefficients_simplify_to_the_seeds_eqs_ts_tc_tr(name):
    derived = coefficients()[name]
    assert sp.simplify(derived - seed_forms()[name]) == 0
    f = to_numeric(derived, [ALPHA])
    for deg in np.linspace(0.0, 89.5, 60):
        assert f(math.radians(deg)) == pytest.approx(float(seed_mp(name, deg)), rel=1e-13)


def test_coefficients_at_35_degrees_are_the_reference_values():
    got = [float(coefficients()[k].subs(ALPHA, mp.radians(35))) for k in ("T_S", "T_C", "T_M")]
    assert got == pytest.approx([0.6512753888, 0.7871136126, 1.496237936], rel=1e-9)


def test_a_corner_reflects_the_fraction_sin2_of_the_energy():
    d = seed_derivations()["T_C"]
    ux, uy, vi = sp.symbols("U_x U_y V_i")
    kept = (d.root[ux] ** 2 + d.root[uy] ** 2) / vi**2
    assert sp.simplify(kept - sp.sin(ALPHA) ** 2) == 0


# --- general junctions -------------------------------------------------------------------------


@pytest.mark.parametrize("k", [1, 2])
def test_general_split_conserves_energy_and_both_momenta_and_is_its_closed_form(k):
    d = general_split(k)
    assert d.energy_change == 0 and d.momentum_change == (0, 0)
    th, mu = d.symbols["theta"], d.symbols["mass"]
    rng = np.random.default_rng(k)
    for _ in range(5):  # any masses, at random points (the symbolic identity needs sin^2 + cos^2 = 1)
        point = {**{t: rng.uniform(-1.5, 1.5) for t in th}, **{m: rng.uniform(0.2, 5.0) for m in mu}}
        for solved, closed in zip(d.velocity_ratios, d.closed_forms):
            assert float(solved.subs(point)) == pytest.approx(float(closed.subs(point)), rel=1e-12)
    if k == 2:
        equal = {mu[0]: 1, mu[1]: 1}
        assert sp.simplify((d.velocity_ratios[0] - d.closed_forms[0]).subs(equal)) == 0


def test_three_way_split_closed_form_matches_a_direct_solve_of_the_collision():
    rng = np.random.default_rng(3)
    for _ in range(20):
        th = rng.uniform(-1.5, 1.5, 3)
        mu = rng.uniform(0.2, 5.0, 3)
        n = mp.matrix([[mp.cos(t), mp.sin(t)] for t in th])
        a = mp.diag([1 / mp.mpf(m) for m in mu]) + n * n.T
        j = mp.lu_solve(a, mp.matrix([2 * mp.cos(t) for t in th]))
        direct = [float(j[q] / mu[q]) for q in range(3)]
        closed = [float(split_velocity_ratio(list(map(sp.Float, th)), list(map(sp.Float, mu)), q)) for q in range(3)]
        numeric = coef.split_velocity_ratios(th, mu)
        assert closed == pytest.approx(direct, rel=1e-12, abs=1e-14)
        assert list(numeric) == pytest.approx(direct, rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_general_merge_conserves_energy_and_momentum_along_the_outgoing_chain(k):
    d = general_merge(k)
    assert d.energy_change == 0 and d.momentum_change == (0,)
    assert sp.simplify(d.velocity_ratios[0] - d.closed_forms[0]) == 0


def test_general_forms_reduce_exactly_to_the_symmetric_one_material_case():
    a = ALPHA
    seed = seed_forms()
    m, A = sp.symbols("m_0 A_0", positive=True)
    assert split_coefficients([a, -a]) == (coefficients()["T_S"],) * 2  # identical, not only equal
    assert split_coefficients([a]) == (coefficients()["T_C"],)
    assert merge_coefficient([a, -a]) == coefficients()["T_M"]
    for expr, name in [
        (corner_coefficient(a, incoming=(m, A), outgoing=(m, A)), "T_C"),
        (split_coefficients([a, -a], incoming=(m, A), outgoing=[(m, A), (m, A)])[1], "T_S"),
        (merge_coefficient([a, -a], incoming=[(m, A), (m, A)], outgoing=(m, A)), "T_M"),
    ]:
        assert sp.simplify(expr - seed[name]) == 0


def test_a_massless_third_branch_takes_nothing_and_leaves_the_two_way_split():
    t1, t2, t3 = sp.symbols("theta_1:4", real=True)
    m1, m2 = sp.symbols("mu_1 mu_2", positive=True)
    for j in (0, 1):
        three = split_velocity_ratio([t1, t2, t3], [m1, m2, 0], j)
        two = split_velocity_ratio([t1, t2], [m1, m2], j)
        assert sp.simplify(three - two) == 0


@pytest.mark.parametrize("angles_deg, beads_out", [
    ((50.0, -35.0), (DEFAULT_BEAD, DEFAULT_BEAD)),
    ((40.0, -30.0), (GLASS, SOFT)),
    ((60.0, 0.0, -60.0), (GLASS, DEFAULT_BEAD, GLASS)),
])
def test_symbolic_and_numeric_general_splits_agree_for_mixed_beads(angles_deg, beads_out):
    angles = [math.radians(a) for a in angles_deg]
    pair = lambda b: (sp.Float(b.mass, 30), sp.Float(prefactor_value(b), 30))  # noqa: E731
    sym = split_coefficients([sp.Float(a, 30) for a in angles], incoming=pair(DEFAULT_BEAD),
                             outgoing=[pair(b) for b in beads_out])
    num = coef.log_split_coefficients(angles, incoming=DEFAULT_BEAD, outgoing=beads_out)
    assert [math.log(float(t)) for t in sym] == pytest.approx(list(num), rel=1e-12, abs=1e-13)


@pytest.mark.parametrize("angles_deg, beads_in", [
    ((35.0, -35.0), (DEFAULT_BEAD, DEFAULT_BEAD)),
    ((50.0, -30.0), (GLASS, DEFAULT_BEAD)),
    ((60.0, 0.0, -60.0), (DEFAULT_BEAD, SOFT, DEFAULT_BEAD)),
])
def test_symbolic_and_numeric_general_merges_agree_for_mixed_beads(angles_deg, beads_in):
    angles = [math.radians(a) for a in angles_deg]
    pair = lambda b: (sp.Float(b.mass, 30), sp.Float(prefactor_value(b), 30))  # noqa: E731
    sym = merge_coefficient([sp.Float(a, 30) for a in angles], incoming=[pair(b) for b in beads_in],
                            outgoing=pair(DEFAULT_BEAD))
    num = coef.log_merge_coefficient(angles, incoming=beads_in, outgoing=DEFAULT_BEAD)
    assert math.log(float(sym)) == pytest.approx(num, rel=1e-12)


def test_merge_at_exactly_equal_symbolic_amplitudes_is_the_amplitude_times_t_m():
    F = sp.Symbol("F", positive=True)
    out = merge_amplitude([F, F], [ALPHA, -ALPHA])
    assert sp.simplify(out - F * coefficients()["T_M"]) == 0
    # In log form there is no ratio to cancel: finite far below the smallest float.
    log_out = sp.expand_log(sp.log(out), force=True)
    f = to_numeric(log_out, [F, ALPHA])
    g = to_numeric(sp.log(F) + sp.expand_log(sp.log(coefficients()["T_M"]), force=True), [F, ALPHA])
    for deg in (1e-9, 35.0, 89.9999):
        assert f(1e-300, math.radians(deg)) == pytest.approx(g(1e-300, math.radians(deg)), rel=1e-13)


# --- network laws ------------------------------------------------------------------------------


def test_per_level_path_words_of_the_middle_and_side_exits():
    T_S, T_C, T_M = sp.symbols("T_S T_C T_M")
    words = network_laws().per_level
    assert words["middle"] == {T_S: 1, T_C: sp.Rational(1, 2), T_M: sp.Rational(1, 2)}
    assert words["side"] == {T_S: 1, T_C: 1, T_M: 0}
    assert words["lateral"] == {T_S: 0, T_C: 1, T_M: -1}


@pytest.mark.parametrize("branch_beads", [6, 16])
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 8])
def test_leading_pass_on_the_paper_network_produces_the_stated_per_level_word(n, branch_beads):
    # laws.py states the word (the seed's Eq. F(r)); the pass must find it: S = N, C = N (1/2 + r), M = N (1/2 - r).
    res = propagate(paper_network(n, branch_beads=branch_beads))
    assert len(res.exits) == n + 1
    for row in res.exits:
        word = exit_word(n, sp.Rational(round(abs(row.r) * 2 * n), 2 * n))
        assert dict(row.path) == {"S": word[sp.Symbol("T_S")], "C": word[sp.Symbol("T_C")], "M": word[sp.Symbol("T_M")]}
    if n % 2 == 0:  # the middle exit: N splits, N/2 corners, N/2 recombinations
        (middle,) = [row for row in res.exits if row.r == 0.0]
        assert dict(middle.path) == {"S": n, "C": n // 2, "M": n // 2}


@pytest.mark.parametrize("law, seed", [("n0", "n0"), ("xi0", "xi0"), ("te_middle", "TE_middle"), ("te_side", "TE_side")])
def test_network_laws_simplify_to_the_seeds_closed_forms(law, seed):
    ours, theirs = getattr(network_laws(), law), seed_law_forms()[seed]
    assert sp.simplify(sp.expand_log(ours - theirs, force=True)) == 0


def test_n0_and_xi0_at_35_degrees_are_2_8815_and_1_5568_not_the_printed_1_57():
    laws = network_laws()
    a = mp.radians(35)
    assert float(laws.n0.subs(ALPHA, a)) == pytest.approx(2.881536428, rel=1e-9)
    assert float(laws.xi0.subs(ALPHA, a)) == pytest.approx(1.556816176, rel=1e-9)
    assert round(float(laws.xi0.subs(ALPHA, a)), 2) == 1.56


def test_energy_coefficients_are_exact_at_30_and_45_degrees_and_the_energy_length_is_three_fifths_n0():
    laws = network_laws()
    assert sp.nsimplify(laws.te_middle.subs(ALPHA, sp.pi / 6)) == sp.Rational(72, 125)  # 0.576
    assert sp.simplify(laws.te_middle.subs(ALPHA, sp.pi / 4)) == sp.Rational(1, 2)
    assert sp.simplify(laws.te_side.subs(ALPHA, sp.pi / 6)) == sp.Rational(9, 25)  # 0.36
    assert sp.simplify(laws.te_side.subs(ALPHA, sp.pi / 4)) == sp.Rational(1, 4)
    assert sp.simplify(laws.energy_decay_length / laws.n0) == sp.Rational(3, 5)


def test_static_even_split_is_the_seeds_eq_static():
    laws = network_laws()
    values = [laws.static_max.subs(LEVELS, n) for n in range(1, 7)]
    assert values == [sp.Rational(1, 2), sp.Rational(1, 2), sp.Rational(3, 8), sp.Rational(3, 8),
                      sp.Rational(5, 16), sp.Rational(5, 16)]
    assert float(laws.static_max.subs(LEVELS, 40)) == pytest.approx(0.1253706876, rel=1e-9)
    assert laws.static_side.subs(LEVELS, 7) == sp.Rational(1, 128)
    n = sp.Symbol("n", positive=True, integer=True)
    seed = seed_law_forms()
    assert sp.combsimp(laws.static_max.subs(LEVELS, 2 * n) - seed["static_max_even"].subs(LEVELS, 2 * n)) == 0
    assert sp.combsimp(laws.static_max.subs(LEVELS, 2 * n + 1) - seed["static_max_odd"].subs(LEVELS, 2 * n + 1)) == 0


@pytest.mark.parametrize("n", [1, 2, 5, 8])
def test_static_forces_of_the_paper_network_are_binomial_over_two_to_the_n(n):
    forces = static_forces(paper_network(n))
    for j in range(n + 1):
        assert forces[f"node.{n}.{j}", f"exit.{j}"] == sp.Rational(math.comb(n, j), 2**n)


# --- numerical stability -----------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.0, 1e-12, math.pi / 2 - 1e-6, math.pi / 2 - 1e-9])
def test_log_forms_of_coefficients_and_laws_are_finite_at_both_ends(alpha):
    for name, expr in coefficients().items():
        lg = to_numeric(sp.expand_log(sp.log(expr), force=True), [ALPHA])(alpha)
        assert math.isfinite(lg)
        assert lg == pytest.approx(float(mp.log(seed_mp(name, mp.degrees(alpha)))), rel=1e-9)
    laws = network_laws()
    for law in (laws.n0, laws.xi0, laws.te_middle, laws.te_side):
        assert math.isfinite(to_numeric(law, [ALPHA])(alpha))


def test_laws_take_their_limits_at_zero_and_ninety_degrees():
    laws = network_laws()
    assert to_numeric(laws.xi0, [ALPHA])(0.0) == pytest.approx(5 / (6 * math.log(4 / 3)), rel=1e-14)
    assert to_numeric(laws.n0, [ALPHA])(math.pi / 2 - 1e-9) < 0.05  # every pulse dies at once
    assert to_numeric(laws.te_middle, [ALPHA])(0.0) == pytest.approx(16 / 27, rel=1e-14)


# --- the numeric bridge ------------------------------------------------------------------------


def test_to_numeric_broadcasts_and_keeps_the_argument_order():
    a, m = sp.symbols("alpha m_0")
    f = to_numeric(m * sp.cos(a), [m, a])
    assert f(2.0, 0.0) == 2.0 and isinstance(f(2.0, 0.0), float)
    out = f(np.array([[1.0], [2.0]]), np.array([0.0, math.pi / 3]))
    assert out.shape == (2, 2) and out[1, 1] == pytest.approx(1.0)
    const = to_numeric(sp.Integer(3), [a])
    assert const(np.zeros(4)).tolist() == [3.0] * 4
    assert canonical_args(m * sp.Symbol("alpha_2") + sp.Symbol("alpha_1") * a) == (a, sp.Symbol("alpha_1"),
                                                                                    sp.Symbol("alpha_2"), m)


@pytest.mark.parametrize("expr, args, message", [
    ("cos(alpha)", [ALPHA], "strings are never lambdified"),
    (1.5, [ALPHA], "takes a sympy expression"),
    (sp.cos(ALPHA) * sp.Symbol("m_0"), [ALPHA], "free symbol\\(s\\) m_0 that are not among the arguments"),
    (sp.cos(ALPHA), ["alpha"], "must be a sympy Symbol"),
])
def test_to_numeric_refuses_strings_and_incomplete_arguments(expr, args, message):
    with pytest.raises(SymbolicError, match=message):
        to_numeric(expr, args)


def test_numeric_function_checks_its_arity():
    with pytest.raises(SymbolicError, match=r"takes 1 argument\(s\) \(alpha\), got 2"):
        to_numeric(sp.cos(ALPHA), [ALPHA])(1.0, 2.0)
