"""LAMMPS beside the DEM (validation/benchmarks/lammps_chain.py): the input it writes is our chain and
our Hertz law; with LAMMPS installed, LAMMPS's peak force on a 20-bead chain is our DEM's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granular_graph.contact import hertz
from granular_graph.dem import build_model, simulate
from granular_graph.topologies import chain, corner
from validation.benchmarks import dem_speed, lammps_chain


def _data_rows(text: str, section: str) -> np.ndarray:
    """The numeric rows of one section ('Atoms # sphere' or 'Velocities') of a LAMMPS data file."""
    block = text.split(f"\n{section}\n\n", 1)[1].split("\n\n", 1)[0]
    return np.array([[float(x) for x in line.split()] for line in block.splitlines()])


@pytest.mark.parametrize("mode", ["2d", "3d"])
def test_input_script_is_hertz_material_of_the_bead_at_our_step(mode):
    model = build_model(chain(20), mode=mode)
    bead = model.beads[0]
    dt = 2.2951145845700688e-07
    text = lammps_chain.input_script(model, dt=dt, steps=1234, data_path="chain.data")
    lines = text.splitlines()
    assert "pair_style granular" in lines
    # E and nu as LAMMPS reads them back exactly; normal damping 0, no tangential force
    assert (f"pair_coeff * * hertz/material {bead.material.youngs_modulus!r} 0.0 {bead.material.poisson_ratio!r} "
            "tangential linear_nohistory 0.0 0.0 damping viscoelastic") in lines
    assert f"set type 1 mass {bead.mass!r}" in lines
    assert f"timestep {dt!r}" in lines and float(repr(dt)) == dt
    assert f"dimension {mode[0]}" in lines
    assert ("fix plane all enforce2d" in lines) == (mode == "2d")
    assert "fix integrate all nve/sphere" in lines
    assert lines[-1] == "run 1234"
    assert "pair/local" not in text  # the timed run holds nothing but the run
    check = lammps_chain.input_script(model, dt=dt, steps=1234, data_path="chain.data", history_path="h.txt")
    mid = lammps_chain.middle_bead(model)
    assert f"group middle id {mid} {mid + 1} {mid + 2}" in check.splitlines()  # LAMMPS IDs = index + 1
    assert "compute middle_pairs middle pair/local force" in check


@pytest.mark.parametrize("mode", ["2d", "3d"])
def test_data_file_holds_every_bead_of_our_model(mode):
    model = build_model(chain(20), mode=mode)
    text = lammps_chain.data_file(model)
    atoms = _data_rows(text, "Atoms # sphere")
    vel = _data_rows(text, "Velocities")
    assert f"{model.n_beads} atoms" in text.splitlines()
    np.testing.assert_array_equal(atoms[:, 0], np.arange(1, model.n_beads + 1))
    np.testing.assert_array_equal(atoms[:, 2], 2.0 * model.radius)  # diameters, exactly
    np.testing.assert_array_equal(atoms[:, 4:7], model.pos)
    np.testing.assert_array_equal(vel[:, 1:4], model.vel)
    assert np.count_nonzero(vel[:, 1:]) == 1 and vel[:, 1].max() == 0.44  # the striker alone moves


def test_lammps_hertz_material_stiffness_is_ours():
    """LAMMPS: F = k a delta, k = (4/3) E_eff, E_eff = 1/sum((1 - nu^2)/E), a = sqrt(delta R_eff)."""
    model = build_model(chain(5))
    mat = model.beads[0].material
    e_eff = 1.0 / (2.0 * (1.0 - mat.poisson_ratio**2) / mat.youngs_modulus)
    r = model.radius[0]
    k_lammps = 4.0 / 3.0 * e_eff * math.sqrt(r * r / (r + r))
    np.testing.assert_allclose(model.contact_k, k_lammps, rtol=1e-15)


@pytest.mark.parametrize("scene, kw, why", [
    (corner(30.0), {}, "2 chains"),
    (chain(10), {"exit": "sensor"}, "sensor or backing walls"),
    (chain(10), {"law": hertz(("viscoelastic", 1e3))}, "elastic Hertz only"),
])
def test_refuses_a_model_lammps_without_walls_would_not_reproduce(scene, kw, why):
    with pytest.raises(ValueError, match=why):
        lammps_chain.input_script(build_model(scene, **kw), dt=1e-7, steps=10, data_path="c.data")


def test_benchmark_says_in_one_line_when_lammps_is_missing(monkeypatch, capsys):
    monkeypatch.setattr(lammps_chain, "find_lammps", lambda: None)
    dem_speed.beside_lammps({})
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and "not found" in out[0] and "pip install 'granular-graph[lammps]'" in out[0]


@pytest.mark.parametrize("mode", ["2d", "3d"])
def test_lammps_peak_force_of_a_20_bead_chain_is_our_dem_s(mode, tmp_path):
    pytest.importorskip("lammps")
    try:
        found = lammps_chain.find_lammps()
    except lammps_chain.LammpsError as e:  # an install without MPICH or GRANULAR: not the package's fault
        pytest.skip(str(e))
    r = simulate(chain(20), mode=mode, safety=150, probes=None)
    run = lammps_chain.run_model(r.model, dt=r.dt, steps=r.steps, lammps=found, workdir=tmp_path)
    assert (run.atoms, run.steps) == (r.model.n_beads, r.steps) and run.loop_time_s > 0.0
    # Same law, same integrator, same step: the runs differ by round-off (measured 1e-11).
    assert run.peak_force == pytest.approx(r.peak_force[run.middle], rel=1e-6)
    assert run.peak_time == pytest.approx(r.peak_time[run.middle], abs=1e-3 * r.dt)
