"""The seed's transmission coefficients and network laws (Eqs. Ts, Tc, Tr, N0, xi0, TE).

Reference values were computed independently from the seed's formulas with
mpmath at 30 digits (not with this package); quoted to 10 significant digits.
"""

import math

import numpy as np
import pytest

from granular_graph import coefficients as c

# alpha_deg: (T_S, T_C, T_M, N0, xi0)
REFERENCE = {
    30.0: (0.6437907648, 0.8414663591, 1.479042785, 3.021252356, 1.773035954),
    35.0: (0.6512753888, 0.7871136126, 1.496237936, 2.881536428, 1.556816176),
    40.0: (0.6572243612, 0.7262811288, 1.509905085, 2.676548596, 1.366372399),
    45.0: (0.6597539554, 0.6597539554, 1.515716567, 2.404491735, 1.202245867),
}


@pytest.mark.parametrize("alpha_deg", sorted(REFERENCE))
def test_coefficients_and_decay_lengths_match_independent_reference(alpha_deg):
    a = math.radians(alpha_deg)
    got = (c.split(a), c.corner(a), c.recombine(a), c.n0(a), c.xi0(a))
    for value, ref in zip(got, REFERENCE[alpha_deg]):
        assert value == pytest.approx(ref, rel=1e-9)


def test_coefficients_are_the_seeds_closed_forms_on_a_dense_grid():
    a = np.radians(np.linspace(0.0, 89.99, 2001))
    cos = np.cos(a)
    np.testing.assert_allclose(c.split(a), (2 * cos / (2 * cos**2 + 1)) ** 1.2, rtol=1e-13)
    np.testing.assert_allclose(c.corner(a), cos**1.2, rtol=1e-13)
    np.testing.assert_allclose(c.recombine(a), (4 * cos / (2 * cos**2 + 1)) ** 1.2, rtol=1e-13)


def test_n0_and_xi0_equal_the_seeds_printed_closed_forms():
    a = np.radians(np.linspace(30.0, 45.0, 31))
    cos2 = np.cos(a) ** 2
    n0_seed = 5.0 / (12.0 * np.log((1 + 2 * cos2) ** 0.75 / (2 * np.cos(a))))
    xi0_seed = 5.0 / (12.0 * np.log(2.0 / np.sqrt(1 + 2 * cos2)))
    np.testing.assert_allclose(c.n0(a), n0_seed, rtol=1e-12)
    np.testing.assert_allclose(c.xi0(a), xi0_seed, rtol=1e-12)


def test_seed_slip_xi0_at_35_degrees_is_1_557_not_1_57():
    assert round(c.xi0(math.radians(35.0)), 3) == 1.557
    assert round(c.n0(math.radians(35.0)), 2) == 2.88


def test_energy_coefficients_match_seed_eqs_te_and_teside_and_their_ranges():
    a = np.radians(np.linspace(30.0, 45.0, 61))
    cos2 = np.cos(a) ** 2
    np.testing.assert_allclose(c.te_middle(a), 16 * cos2**2 / (1 + 2 * cos2) ** 3, rtol=1e-12)
    np.testing.assert_allclose(c.te_side(a), 4 * cos2**2 / (1 + 2 * cos2) ** 2, rtol=1e-12)
    # The seed: 1/2 <= TE_middle < 0.58 and 1/4 <= TE_side < 0.36 (0.576 and 0.36 at 30 degrees).
    assert c.te_middle(math.radians(45.0)) == pytest.approx(0.5, rel=1e-12)
    assert c.te_middle(math.radians(30.0)) == pytest.approx(0.576, rel=1e-12)
    assert c.te_side(math.radians(45.0)) == pytest.approx(0.25, rel=1e-12)
    assert c.te_side(math.radians(30.0)) == pytest.approx(0.36, rel=1e-12)
    assert np.all(np.diff(c.te_middle(a)) < 0) and np.all(np.diff(c.te_side(a)) < 0)
    # N0 = -5 / (3 log TE_middle), the seed's relation.
    np.testing.assert_allclose(c.n0(a), -5.0 / (3.0 * np.log(c.te_middle(a))), rtol=1e-12)


def test_corner_energy_loss_plus_transmitted_energy_is_one():
    a = np.radians(np.linspace(0.0, 89.0, 90))
    np.testing.assert_allclose(c.corner_energy_loss(a) + c.energy_fraction(c.corner(a)), 1.0, rtol=1e-13)


@pytest.mark.parametrize("alpha_deg", [89.9, 89.999999, 90.0 - 1e-9])
def test_logs_stay_finite_and_ordered_near_90_degrees(alpha_deg):
    a = math.radians(alpha_deg)
    logs = [c.log_split(a), c.log_corner(a), c.log_recombine(a)]
    assert all(math.isfinite(x) for x in logs)
    assert c.log_corner(a) < c.log_split(a) < c.log_recombine(a)
    assert c.split(math.radians(89.9)) == pytest.approx(0.001125862610, rel=1e-8)


# --- general junctions (asymmetric, k-way, mixed beads) ----------------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from granular_graph.errors import UnsupportedJunctionError  # noqa: E402
from granular_graph.materials import DEFAULT_BEAD, Bead, Material  # noqa: E402
from granular_graph.solitary import amplitude_from_effective_velocity, effective_velocity  # noqa: E402

GLASS = Bead(Material("glass", density=2500.0, youngs_modulus=63e9, poisson_ratio=0.2), 0.006)
bends = st.floats(-1.55, 1.55)
masses = st.floats(0.1, 10.0)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(bends, masses), min_size=1, max_size=4))
def test_a_split_conserves_energy_and_both_components_of_momentum(branches):
    th = [t for t, _ in branches]
    mu = [m for _, m in branches]
    v = c.split_velocity_ratios(th, mu)
    # The incident (mass 1, velocity (1, 0)) keeps whatever momentum the branches do not take ...
    ux = 1.0 - sum(m * vj * math.cos(t) for m, vj, t in zip(mu, v, th))
    uy = -sum(m * vj * math.sin(t) for m, vj, t in zip(mu, v, th))
    # ... and the collision is elastic.
    assert ux**2 + uy**2 + sum(m * vj**2 for m, vj in zip(mu, v)) == pytest.approx(1.0, rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 1.55), masses, st.floats(0.2, 5.0)), min_size=1, max_size=4))
def test_a_merge_conserves_energy_and_momentum_along_the_outgoing_chain(chains):
    th, nu, v = zip(*chains)
    vt = c.merge_velocity_ratio(th, nu, v)
    impulses = c.merge_impulses(th, nu, v)
    after = [vj - j / n for vj, j, n in zip(v, impulses, nu)]  # each incident keeps this along its chain
    before_e = sum(n * vj**2 for n, vj in zip(nu, v))
    assert sum(n * u**2 for n, u in zip(nu, after)) + vt**2 == pytest.approx(before_e, rel=1e-12)
    before_p = sum(n * vj * math.cos(t) for n, vj, t in zip(nu, v, th))
    assert sum(n * u * math.cos(t) for n, u, t in zip(nu, after, th)) + vt == pytest.approx(before_p, rel=1e-12, abs=1e-12)


def test_general_forms_reduce_to_the_seeds_on_a_dense_grid():
    for a in np.radians(np.linspace(0.0, 89.99, 400)):
        assert c.log_split_coefficients([a, -a]) == pytest.approx((c.log_split(a),) * 2, rel=1e-13, abs=1e-14)
        assert c.log_corner_coefficient(a) == pytest.approx(c.log_corner(a), rel=1e-13, abs=1e-14)
        assert c.log_merge_coefficient([a, -a]) == pytest.approx(c.log_recombine(a), rel=1e-13, abs=1e-14)
        # Chains of one bead kind given as beads are still the seed's coefficients.
        assert c.log_corner_coefficient(a, incoming=DEFAULT_BEAD, outgoing=DEFAULT_BEAD) == pytest.approx(
            c.log_corner(a), rel=1e-13, abs=1e-14)


def test_mirror_branches_get_bit_identical_coefficients():
    a = math.radians(37.3)
    left, right = c.log_split_coefficients([a, -a])
    assert left == right
    three = c.log_split_coefficients([a, 0.0, -a])
    assert three[0] == three[2]


@pytest.mark.parametrize("bend_deg", [0.0, 1e-10, 30.0, 89.9, 90.0 - 1e-7])
def test_a_corner_between_beads_is_the_free_elastic_collision_of_their_quasi_particles(bend_deg):
    a = math.radians(bend_deg)
    m_i, m_t = DEFAULT_BEAD.mass, GLASS.mass
    v_t = 2 * m_i / (m_i + m_t) * math.cos(a) * effective_velocity(DEFAULT_BEAD, 48.7)
    expected = math.log(amplitude_from_effective_velocity(GLASS, v_t) / 48.7)
    assert c.log_corner_coefficient(a, incoming=DEFAULT_BEAD, outgoing=GLASS) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("a", [0.0, 1e-12, math.pi / 2 - 1e-6, math.pi / 2 - 1e-9])
def test_general_junctions_stay_finite_at_both_ends(a):
    logs = list(c.log_split_coefficients([a, -a], incoming=DEFAULT_BEAD, outgoing=[GLASS, DEFAULT_BEAD]))
    logs += list(c.log_split_coefficients([a, 0.0, -a]))
    logs.append(c.log_merge_coefficient([a, -a, 0.0], incoming=[GLASS, GLASS, DEFAULT_BEAD], outgoing=DEFAULT_BEAD))
    assert all(math.isfinite(x) for x in logs)


def test_a_branch_the_incident_is_deflected_away_from_is_refused_naming_it():
    with pytest.raises(UnsupportedJunctionError, match="upper at 89 degrees would receive no impulse"):
        c.log_split_coefficients([math.radians(89.0), math.radians(29.0)], names=["upper", "lower"])
    # Branches on both sides of the incoming axis are always pushed.
    assert all(v > 0 for v in c.split_velocity_ratios([math.radians(89.0), math.radians(-1.0)]))
