"""Many scenes at once (granular_graph.dem.batch): every result is the single run's."""

from __future__ import annotations

import numpy as np
import pytest

from granular_graph.contact import hertz
from granular_graph.dem import build_model, simulate, simulate_many
from granular_graph.dem.batch import STEP_SPREAD, disjoint_union
from granular_graph.errors import DemOptionError, GranularGraphError
from granular_graph.materials import Bead, get_material
from granular_graph.propagation import propagate
from granular_graph.topologies import chain, corner, y_merge, y_split

SMALL = Bead(get_material("steel_420c"), 0.006)


def struck(G, v):
    G.nodes["source"]["striker_velocity"] = v
    return G


def mixed_scenes():
    """Junctions, chains and corners of several sizes; two bead sizes and two strikers: three time steps."""
    return [y_split(35.0, 10, 13), chain(27), corner(40.0, 14, 10), y_split(45.0, 8, 20, bead=SMALL), chain(5),
            struck(corner(25.0, 6, 14), 0.9), y_merge(30.0, 8, 6), chain(17, bead=SMALL)]


def assert_same_run(batched, alone):
    """Bit for bit but the peak times, which agree to round-off (module docstring of dem.batch)."""
    assert batched.dt == alone.dt and batched.steps == alone.steps
    assert batched.t_end == alone.t_end
    assert np.array_equal(batched.peak_force, alone.peak_force, equal_nan=True)
    np.testing.assert_array_equal(np.isnan(batched.peak_time), np.isnan(alone.peak_time))
    seen = np.isfinite(alone.peak_time)
    np.testing.assert_allclose(batched.peak_time[seen], alone.peak_time[seen], rtol=1e-12, atol=0)
    assert np.array_equal(batched.probe_beads, alone.probe_beads)
    assert batched.probe_t.shape == alone.probe_t.shape and np.array_equal(batched.probe_t, alone.probe_t)
    assert batched.probe_force.shape == alone.probe_force.shape
    assert np.array_equal(batched.probe_force, alone.probe_force)
    assert np.array_equal(batched.final_pos, alone.final_pos) and np.array_equal(batched.final_vel, alone.final_vel)
    assert batched.energy[0] == alone.energy[0] and batched.dissipated == alone.dissipated
    for a, b in zip(batched.exits_table(), alone.exits_table()):
        assert a["node"] == b["node"] and a["amplitude"] == b["amplitude"]
        assert a["time"] == pytest.approx(b["time"], rel=1e-12)


@pytest.mark.parametrize("mode", ["2d", "3d"])
@pytest.mark.parametrize("probes", ["exits", "all"])
def test_every_scene_of_a_batch_runs_as_it_runs_alone(mode, probes):
    scenes = mixed_scenes()
    results = simulate_many(scenes, mode=mode, probes=probes)
    assert [r.graph for r in results] == scenes  # in the list's order
    singles = [simulate(G, mode=mode, probes=probes) for G in scenes]
    for batched, alone in zip(results, singles):
        assert_same_run(batched, alone)
    assert len({r.dt for r in results}) == 3  # three time steps
    batches: dict = {}
    for r in results:
        batches.setdefault(id(r.settings["batch"]), []).append(r)
    for batch in batches.values():  # each batch: one time step, scenes of like length
        assert len({r.dt for r in batch}) == 1 and all(r.settings["batch"]["scenes"] == len(batch) for r in batch)
        assert max(r.steps for r in batch) <= STEP_SPREAD * min(r.steps for r in batch)
        assert sum(r.wall_time_s for r in batch) == pytest.approx(batch[0].settings["batch"]["wall_time_s"])
    # the junction, the corner and the chain of 27 beads run together; at the exits their probe
    # strides differ (the batch records at their greatest common divisor)
    assert sorted(len(b) for b in batches.values()) == [1, 1, 1, 1, 1, 3]
    assert probes == "all" or any(len({r.settings["probe_stride"] for r in b}) == 3 for b in batches.values())


def test_energy_record_is_the_initial_and_the_final_energy_of_each_scene():
    scenes = [y_split(35.0, 10, 13), chain(30)]
    for res in simulate_many(scenes, mode="2d"):
        assert res.energy_t.tolist() == [0.0, res.t_end]
        assert res.max_relative_energy_drift < 1e-6  # velocity Verlet, the default step
        alone = simulate(res.graph, mode="2d")
        assert res.energy[0] == alone.energy[0]


def test_small_batches_and_one_scene_a_batch_give_the_same_results():
    scenes = mixed_scenes()[:5]
    whole = simulate_many(scenes, mode="2d")
    for batch_beads in (60, 1):
        split = simulate_many(scenes, mode="2d", batch_beads=batch_beads)
        for a, b in zip(split, whole):
            assert_same_run(a, b)
        if batch_beads == 1:
            assert all(r.settings["batch"]["scenes"] == 1 for r in split)
        else:
            assert all(r.settings["batch"]["beads"] <= 60 or r.settings["batch"]["scenes"] == 1 for r in split)


def test_a_damped_law_runs_each_scene_alone_with_its_own_dissipated_work():
    law = hertz(("viscoelastic", 2000.0))
    scenes = [chain(12), y_split(35.0, 8, 8)]
    for batched, G in zip(simulate_many(scenes, mode="2d", law=law), scenes):
        alone = simulate(G, mode="2d", law=law)
        assert batched.settings["batch"]["scenes"] == 1 and batched.dissipated > 0
        assert_same_run(batched, alone)
        assert batched.energy[-1] == pytest.approx(alone.energy[-1], rel=1e-6)  # kinetic + stored + dissipated


def test_expected_is_one_analytic_result_per_scene():
    scenes = [y_split(40.0, 10, 10), corner(30.0, 10, 10)]
    expected = [propagate(G) for G in scenes]
    for batched, G, exp in zip(simulate_many(scenes, mode="2d", expected=expected), scenes, expected):
        assert batched.settings["estimate"] == "expected"
        assert_same_run(batched, simulate(G, mode="2d", expected=exp))
    with pytest.raises(DemOptionError, match="one analytic result .* per scene: a sequence of 2"):
        simulate_many(scenes, expected=expected[:1])


def test_a_bad_scene_is_named_by_its_position_before_anything_runs():
    seen = []
    bad = chain(10)
    bad.nodes["source"]["striker_velocity"] = 100.0  # beyond the Hertz law's range
    with pytest.raises(GranularGraphError, match=r"^graphs\[2\]: source 'source': striker velocity 100 m/s") as err:
        simulate_many([chain(10), y_split(), bad], mode="2d", on_estimate=seen.append)
    assert err.value.index == 2 and seen == []
    with pytest.raises(GranularGraphError, match=r"^graphs\[1\]: dt = 3e-06 s cannot resolve a contact"):
        simulate_many([chain(10), chain(10, bead=SMALL)], dt=3e-6)  # the smaller beads' contact is shorter


def test_options_are_checked_once_and_unknown_ones_refused():
    with pytest.raises(DemOptionError, match="^safety must be a finite number >= 10"):
        simulate_many([chain(5)], safety=2)
    with pytest.raises(DemOptionError, match="stride is not an option of simulate_many.*valid: expected, batch_beads"):
        simulate_many([chain(5)], stride=3)
    with pytest.raises(DemOptionError, match="batch_beads must be an integer >= 1"):
        simulate_many([chain(5)], batch_beads=0)


def test_an_empty_list_gives_no_results():
    assert simulate_many([]) == []


def test_on_estimate_sees_every_scene_in_order():
    seen = []
    scenes = [chain(5), chain(9)]
    simulate_many(scenes, mode="2d", on_estimate=seen.append)
    assert [e.beads for e in seen] == [build_model(G, mode="2d").n_beads for G in scenes]


def test_the_disjoint_union_offsets_contacts_and_walls_and_refuses_mixed_modes():
    a, b = build_model(corner(40.0, 5, 5), mode="2d"), build_model(chain(4), mode="2d")
    u = disjoint_union([a, b])
    assert u.n_beads == a.n_beads + b.n_beads
    assert np.array_equal(u.contact_i[len(a.contact_i):], b.contact_i + a.n_beads)
    assert np.array_equal(u.wall_bead, a.wall_bead)  # the corner's backing; the chain has none
    assert u.chain_beads[1, ("source", "exit")].tolist() == (b.chain_beads["source", "exit"] + a.n_beads).tolist()
    with pytest.raises(GranularGraphError, match="a union has one mode and one law"):
        disjoint_union([a, build_model(chain(4), mode="3d")])
