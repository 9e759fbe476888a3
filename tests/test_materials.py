"""Materials, beads and the seed's Hertz stiffness K_ij."""

import math

import numpy as np
import pytest

from granular_graph.errors import MaterialError
from granular_graph.materials import (
    DEFAULT_BEAD,
    STEEL_420C,
    VEROCLEAR,
    Bead,
    Material,
    bead_bead_stiffness,
    bead_wall_stiffness,
    get_material,
    hertz_stiffness,
)


def seed_k(e1, nu1, r1, e2, nu2, r2):
    """The seed's K_ij, typed from its DEM section."""
    return 4.0 / 3.0 / ((1 - nu1**2) / e1 + (1 - nu2**2) / e2) * math.sqrt(r1 * r2 / (r1 + r2))


def test_presets_carry_the_seed_values_and_a_source():
    assert (STEEL_420C.density, STEEL_420C.youngs_modulus, STEEL_420C.poisson_ratio) == (7800.0, 200e9, 0.28)
    assert (VEROCLEAR.density, VEROCLEAR.youngs_modulus, VEROCLEAR.poisson_ratio) == (1045.0, 2.5e9, 0.35)
    assert "seed" in STEEL_420C.source and "seed" in VEROCLEAR.source
    assert DEFAULT_BEAD.diameter == 0.0095 and DEFAULT_BEAD.material is STEEL_420C


def test_bead_mass_is_density_times_sphere_volume():
    assert DEFAULT_BEAD.mass == pytest.approx(7800 * 4 / 3 * math.pi * 0.00475**3, rel=1e-14)


@pytest.mark.parametrize("other", [DEFAULT_BEAD, Bead(VEROCLEAR, 0.02), Bead(STEEL_420C, 0.001)])
def test_bead_bead_stiffness_is_the_seeds_kij_and_symmetric(other):
    a, b = DEFAULT_BEAD, other
    ref = seed_k(a.material.youngs_modulus, a.material.poisson_ratio, a.radius,
                 b.material.youngs_modulus, b.material.poisson_ratio, b.radius)
    assert bead_bead_stiffness(a, b) == pytest.approx(ref, rel=1e-14)
    assert bead_bead_stiffness(b, a) == pytest.approx(ref, rel=1e-14)


def test_wall_is_the_limit_of_an_infinitely_large_sphere():
    k_wall = bead_wall_stiffness(DEFAULT_BEAD, VEROCLEAR)
    # a 1e9 m sphere is no Bead (D <= 10 m), but the stiffness function takes its radius
    k_big = hertz_stiffness(STEEL_420C.compliance, DEFAULT_BEAD.radius, VEROCLEAR.compliance, 0.5e9)
    assert k_wall == pytest.approx(k_big, rel=1e-9)
    c = (1 - 0.28**2) / 200e9 + (1 - 0.35**2) / 2.5e9
    assert k_wall == pytest.approx(4 / 3 / c * math.sqrt(0.00475), rel=1e-14)


def test_hertz_stiffness_vectorises():
    c = STEEL_420C.compliance
    k = hertz_stiffness(c, np.array([0.001, 0.002]), c, np.array([0.001, np.inf]))
    assert k.shape == (2,)
    assert k[1] == pytest.approx(4 / 3 / (2 * c) * math.sqrt(0.002))


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"density": -1.0, "youngs_modulus": 1e9, "poisson_ratio": 0.3}, "density"),
        ({"density": 1.0, "youngs_modulus": float("nan"), "poisson_ratio": 0.3}, "youngs_modulus"),
        ({"density": 1.0, "youngs_modulus": 1e9, "poisson_ratio": 0.5}, "poisson_ratio"),
    ],
)
def test_unphysical_material_is_refused_naming_the_key(kwargs, key):
    with pytest.raises(MaterialError, match=key):
        Material("bad", **kwargs)


def test_bad_bead_and_unknown_preset_are_refused():
    with pytest.raises(MaterialError, match="diameter"):
        Bead(STEEL_420C, 0.0)
    with pytest.raises(MaterialError, match="material"):
        Bead("steel", 0.01)
    with pytest.raises(MaterialError, match="valid presets: aluminium_6061, brass, ptfe, soda_lime_glass, "
                                            "steel_420c, veroclear"):
        get_material("bronze")
