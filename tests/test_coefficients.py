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
