"""Fast versions of the paper reproductions in validation/ (the full runs live there)."""

import math

import pytest

from validation.coefficients_vs_angle import run as coefficients_vs_angle
from validation.exit_profiles import run as exit_profiles
from validation.speed_accuracy import run as speed_accuracy
from validation.static_vs_dynamic import run as static_vs_dynamic
from validation.table1.run import campaign


@pytest.fixture(scope="module")
def long_branch():
    return campaign(16, range(1, 5), "3d")


@pytest.fixture(scope="module")
def short_branch():
    return campaign(6, range(1, 5), "3d")


def test_long_branch_dem_reproduces_the_seeds_n0_2_9_and_xi0_1_4_within_5_percent(long_branch):
    assert long_branch["N0"] == pytest.approx(2.9, rel=0.05)
    assert long_branch["xi0"] == pytest.approx(1.4, rel=0.05)


def test_short_branch_dem_reproduces_the_seeds_n0_4_7_and_xi0_1_1_within_15_percent(short_branch):
    assert short_branch["N0"] == pytest.approx(4.7, rel=0.15)
    assert short_branch["xi0"] == pytest.approx(1.1, rel=0.15)


def test_short_branches_decay_slower_than_the_theory_because_pulses_overlap(long_branch, short_branch):
    """The seed's explanation of its Table 1: long chains let trailing pulses separate
    (N0 close to the theory's 2.88); short ones do not (N0 larger)."""
    theory = 2.8815
    assert abs(long_branch["N0"] / theory - 1) < 0.05
    assert short_branch["N0"] > 1.3 * theory


def test_mirror_exits_of_the_dem_networks_are_equal(long_branch):
    for row in long_branch["rows"]:
        f = row["amplitude"]
        assert all(math.isclose(a, b, rel_tol=1e-9) for a, b in zip(f, f[::-1]))


def test_energy_coefficient_of_the_middle_exit_at_35_degrees_matches_seed_eq_te():
    te_middle, te_side = coefficients_vs_angle.energy_coefficients(35.0, range(1, 5))
    assert te_middle == pytest.approx(0.5608, rel=0.03)  # 16 cos^4 / (1 + 2 cos^2)^3 at 35 degrees
    assert te_side == pytest.approx(0.3283, rel=0.08)  # 4 cos^4 / (1 + 2 cos^2)^2


def test_static_even_split_is_the_seeds_eq_static():
    static_middle = static_vs_dynamic.static_middle
    # references computed independently from the seed's factorial forms
    assert [static_middle(n) for n in range(1, 7)] == [0.5, 0.5, 0.375, 0.375, 0.3125, 0.3125]
    assert static_middle(40) == pytest.approx(0.1253706876, rel=1e-9)


def test_granular_network_mitigates_faster_than_the_static_split():
    result = static_vs_dynamic.run(quick=True)
    static = {row["levels"]: row["static_middle"] for row in result["theory"]}
    qp = {row["levels"]: row["quasi_particle_middle"] for row in result["theory"]}
    assert qp[20] < 0.01 * static[20]  # exponential against a power law
    for row in result["dem"]:
        if row["levels"] >= 3:
            assert row["middle"] < static[row["levels"]]


def test_exit_profiles_show_the_leading_pulse_and_its_trailing_train():
    result = exit_profiles.run(quick=True)
    n2 = result["networks"][1]
    assert n2["levels"] == 2 and n2["leading_normalised"][1] == 1.0
    # side / middle of N = 2: the quasi-particle T_C / T_M = 0.526; the DEM within 5 %
    assert n2["leading_normalised"][0] == pytest.approx(n2["theory_normalised"][0], rel=0.05)
    assert all(len(train["peaks"]) >= 2 for train in n2["trains"])  # trailing pulses follow


def test_fidelity_ladder_errors_shrink_towards_the_reference():
    result = speed_accuracy.run(only=["Y-split"])
    err = {r["level"]: r["amp_err_max"] for r in result["rows"]}
    assert err["DEM 3d rk4 fine"] == 0.0  # the reference itself
    assert err["DEM 3d verlet"] < 1e-3
    assert err["DEM 2d verlet coarse"] < 0.02
    assert err["leading pass"] < 0.02 and err["pass + trains"] == err["leading pass"]


def test_general_junctions_agree_with_the_dem():
    """The asymmetric split and the steel -> aluminium corner of the ladder, leading pass
    against the DEM reference (measured: 0.5 % and 5.2 %)."""
    result = speed_accuracy.run(only=["asymmetric split", "mixed-material corner"])
    err = {(r["scene"], r["level"]): r["amp_err_max"] for r in result["rows"]}
    assert err["asymmetric split", "leading pass"] < 0.02
    assert err["mixed-material corner", "leading pass"] < 0.08
