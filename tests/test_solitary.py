"""Solitary-wave relations: derived constants, scaling laws, the striker, and the discrete wave."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from granular_graph import solitary as sw
from granular_graph.errors import ExcitationError
from granular_graph.materials import DEFAULT_BEAD, VEROCLEAR, Bead

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validation" / "solitary_wave"))
from measure import measure  # noqa: E402  (independent scipy integration of a Hertz chain)

B = DEFAULT_BEAD
GLASSY = Bead(VEROCLEAR, 0.004)


def test_quasi_particle_constants_are_the_seeds_1_345_and_1_385():
    # Exact forms from the cos^4 hump: m_eff/m = (36/133) pi sqrt(10)/2, V_eff/v_m = 133/96.
    assert sw.M_EFF_RATIO == pytest.approx(36 / 133 * math.pi * math.sqrt(10) / 2, rel=1e-14)
    assert sw.V_EFF_RATIO == pytest.approx(133 / 96, rel=1e-14)
    assert round(sw.M_EFF_RATIO, 3) == 1.345 and round(sw.V_EFF_RATIO, 3) == 1.385


def test_pulse_is_about_five_diameters_wide():
    assert sw.pulse_width(B) / B.diameter == pytest.approx(4.967294133, rel=1e-9)


def test_long_wave_speed_is_nesterenkos_0_6802_formula():
    fm = 69.8
    f = sw.particle_from_contact(fm)
    mat = B.material
    ref = 0.6802 * (2 * mat.youngs_modulus / (B.diameter * (1 - mat.poisson_ratio**2))) ** (1 / 3) \
        * fm ** (1 / 6) / math.sqrt(mat.density)
    assert sw.long_wave_speed(B, f) == pytest.approx(ref, rel=1e-4)  # 0.6802 has 4 digits


def test_effective_velocity_is_the_seeds_formula():
    f = np.geomspace(1e-3, 1e3, 7)
    # The seed's 1.385 is 133/96 rounded; everything else is identical.
    np.testing.assert_allclose(sw.effective_velocity(B, f), sw.seed_effective_velocity(B, f) * (133 / 96) / 1.385,
                               rtol=1e-12)


@pytest.mark.parametrize("bead", [B, GLASSY])
def test_scaling_laws_speed_f16_veff_f56_energy_f53_momentum_f56(bead):
    f, k = 37.0, 3.7
    assert sw.wave_speed(bead, k * f) / sw.wave_speed(bead, f) == pytest.approx(k ** (1 / 6), rel=1e-13)
    assert sw.effective_velocity(bead, k * f) / sw.effective_velocity(bead, f) == pytest.approx(k ** (5 / 6), rel=1e-13)
    assert sw.energy(bead, k * f) / sw.energy(bead, f) == pytest.approx(k ** (5 / 3), rel=1e-13)
    assert sw.momentum(bead, k * f) / sw.momentum(bead, f) == pytest.approx(k ** (5 / 6), rel=1e-13)
    assert sw.pulse_duration(bead, k * f) / sw.pulse_duration(bead, f) == pytest.approx(k ** (-1 / 6), rel=1e-13)


def test_energy_and_momentum_are_those_of_the_quasi_particle():
    f = 48.7
    m, v = sw.effective_mass(B), sw.effective_velocity(B, f)
    assert sw.energy(B, f) == pytest.approx(0.5 * m * v**2, rel=1e-14)
    assert sw.momentum(B, f) == pytest.approx(m * v, rel=1e-14)


def test_striker_amplitude_grows_as_v_to_the_6_5():
    v = np.array([1e-3, 0.44, 0.88, 5.0])
    f = sw.striker_amplitude(B, v)
    np.testing.assert_allclose(f / f[1], (v / v[1]) ** 1.2, rtol=1e-12)


def test_striker_at_0_44_m_s_gives_the_seeds_48_7_n_within_3_percent():
    assert sw.striker_amplitude(B, 0.44) == pytest.approx(48.7, rel=0.03)


def test_particle_contact_conversion_round_trips():
    f = np.geomspace(1e-6, 1e4, 11)
    np.testing.assert_allclose(sw.particle_from_contact(sw.contact_from_particle(f)), f, rtol=1e-15)
    assert sw.contact_from_particle(1.0) == pytest.approx(1 / 0.7073239)


def test_log_wave_speed_handles_amplitudes_that_underflow():
    lf = math.log(1e-300) - 1000.0
    assert math.isfinite(sw.log_wave_speed(B, lf))
    assert sw.log_wave_speed(B, lf) == pytest.approx(sw.log_wave_speed(B, math.log(1.0)) + lf / 6, rel=1e-14)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_non_positive_amplitude_or_velocity_is_refused(bad):
    with pytest.raises(ExcitationError, match="amplitude"):
        sw.wave_speed(B, bad)
    with pytest.raises(ExcitationError, match="striker velocity"):
        sw.striker_amplitude(B, bad)


def test_discrete_chain_reproduces_the_measured_wave_constants():
    """Re-measure with an independent scipy integration (reduced size; full run in validation/)."""
    r = measure(n_beads=36, v0=0.44, rtol=1e-10, probes=range(16, 24))
    assert r["ratio"] == pytest.approx(sw.PARTICLE_TO_CONTACT, rel=1e-5)
    assert r["speed_over_long_wave"] == pytest.approx(sw.DISCRETE_SPEED_RATIO, rel=2e-4)
    # The package's speed at the measured amplitude is the measured speed.
    assert sw.wave_speed(B, r["particle_force"]) == pytest.approx(r["speed"], rel=2e-4)
    # The quasi-particle striker model lands within 0.5 % of the discrete chain.
    assert sw.striker_amplitude(B, 0.44) == pytest.approx(r["particle_force"], rel=5e-3)


def test_discrete_ratio_is_the_same_for_another_material_and_size():
    r = measure(n_beads=36, v0=0.1, rtol=1e-10, probes=range(16, 24), E=2.5e9, nu=0.35, rho=1045.0, D=0.004)
    assert r["ratio"] == pytest.approx(sw.PARTICLE_TO_CONTACT, rel=1e-5)
    assert r["speed"] == pytest.approx(sw.wave_speed(GLASSY, r["particle_force"]), rel=2e-4)
