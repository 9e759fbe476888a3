"""The DEM at scale: blocks of sleeping beads, coloured contacts on threads, quiet beads frozen.

References: the elastic golden results (tests/data/elastic_golden.npz) pin the serial arithmetic bit
for bit; here the threaded, coloured path is compared with the serial one, and the freeze option
with the full run, on the quantities a user reads (leading peaks, probe traces).
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from granular_graph.contact import HERTZ
from granular_graph.dem import Stepper, build_model, kernels, simulate
from granular_graph.dem import stepper as stepper_module
from granular_graph.topologies import chain, paper_network


def test_no_two_contacts_of_a_colour_share_a_bead():
    rng = np.random.default_rng(3)
    n = 400
    ci = rng.integers(0, n, 3000)
    cj = (ci + rng.integers(1, 5, 3000)) % n
    colour = kernels.contact_colours(n, ci.astype(np.int64), cj.astype(np.int64))
    for k in np.unique(colour):
        beads = np.concatenate([ci[colour == k], cj[colour == k]])
        assert len(np.unique(beads)) == len(beads), k
    degree = np.bincount(np.concatenate([ci, cj]), minlength=n).max()
    assert colour.max() < 2 * degree - 1  # greedy bound


def test_a_chain_takes_two_colours():
    m = build_model(chain(50), mode="2d")
    assert set(kernels.contact_colours(m.n_beads, m.contact_i, m.contact_j)) == {0, 1}


def _run(G, threads, coloured, mode="2d"):
    numba.set_num_threads(threads)
    try:
        return simulate(G, mode=mode, probes="exits")
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


@pytest.mark.parametrize("mode", ["2d", "3d"])
def test_coloured_contacts_on_threads_give_the_serial_result_whatever_the_thread_count(monkeypatch, mode):
    G = paper_network(2, branch_beads=6)
    plain = _run(G, 1, False, mode)
    monkeypatch.setattr(stepper_module, "PARALLEL_BEADS", 1)  # colour this small scene, run it threaded
    one = _run(G, 1, True, mode)
    two = _run(G, min(2, numba.config.NUMBA_NUM_THREADS), True, mode)
    for key in ("peak_force", "peak_time", "probe_force", "final_pos", "final_vel"):
        assert np.array_equal(getattr(one, key), getattr(two, key), equal_nan=True), key
    # colour order sums a junction bead's forces in another order than index order: round-off only
    ok = np.isfinite(plain.peak_force)
    assert np.array_equal(ok, np.isfinite(one.peak_force))
    assert np.max(np.abs(one.peak_force[ok] / plain.peak_force[ok] - 1)) < 1e-12
    assert np.max(np.abs(one.energy / plain.energy - 1)) < 1e-12


def test_a_stepper_says_when_it_runs_on_threads(monkeypatch):
    m = build_model(chain(30), mode="2d")
    assert Stepper(m, 1e-8).threads == 1
    monkeypatch.setattr(stepper_module, "PARALLEL_BEADS", 10)
    assert Stepper(m, 1e-8).threads == numba.get_num_threads()
    assert Stepper(m, 1e-8, integrator="rk4").threads == 1


def test_overlaps_come_back_in_the_model_contact_order_when_coloured(monkeypatch):
    m = build_model(chain(40), mode="2d")
    plain = Stepper(m, 2e-8).step(3000)
    monkeypatch.setattr(stepper_module, "PARALLEL_BEADS", 10)
    coloured = Stepper(m, 2e-8).step(3000)
    assert np.max(np.abs(coloured.overlaps() - plain.overlaps())) <= 1e-12 * np.max(plain.overlaps())


def _state(st):
    peak, t = st.leading_peaks()
    return [st.disp, st.vel, st.force, peak, t, np.array([st.dissipated, st.energy()])]


@pytest.mark.parametrize("mode, damping, parallel", [("2d", None, False), ("3d", None, False),
                                                     ("3d", ("tsuji", 0.85), False), ("2d", ("tsuji", 0.9), True)])
def test_steps_in_one_call_give_the_state_of_steps_one_at_a_time(monkeypatch, mode, damping, parallel):
    # Within one call the kernel runs a step's second half kick, the trackers and the next step's first
    # half kick as one pass; a call of one step never does.  The same arithmetic: bit for bit.
    if parallel:
        monkeypatch.setattr(stepper_module, "PARALLEL_BEADS", 1)  # coloured, on the threads
    law = HERTZ if damping is None else HERTZ.with_damping(damping)
    m = build_model(paper_network(2, branch_beads=6), mode=mode, law=law)
    fused = Stepper(m, 2e-8).step(4000)
    single = Stepper(m, 2e-8)
    for _ in range(4000):
        single.step(1)
    assert fused.steps == single.steps == 4000
    assert float(np.max(fused.particle_force())) > 1.0  # the pulse is in the network
    for a, b in zip(_state(fused), _state(single)):
        assert np.array_equal(a, b, equal_nan=True)


def test_a_large_model_keeps_its_contacts_by_colour_and_its_stepper_runs_on_them(monkeypatch):
    G = paper_network(3, branch_beads=6)
    monkeypatch.setattr(stepper_module, "PARALLEL_BEADS", 10**9)
    plain = build_model(G, mode="2d")  # built below the threshold: pairs in index order
    monkeypatch.setattr(stepper_module, "PARALLEL_BEADS", 10)
    grouped = build_model(G, mode="2d")
    order, ptr = kernels.colour_order(plain.n_beads, plain.contact_i, plain.contact_j)
    assert np.array_equal(grouped.contact_i, plain.contact_i[order])
    assert np.array_equal(grouped.contact_k, plain.contact_k[order])
    assert np.array_equal(grouped.contact_touch, plain.contact_touch[order])
    again, _ = kernels.colour_order(grouped.n_beads, grouped.contact_i, grouped.contact_j)
    assert np.array_equal(again, np.arange(len(again)))  # grouped contacts keep their order
    st_plain, st_grouped = Stepper(plain, 2e-8), Stepper(grouped, 2e-8)
    assert st_grouped.contacts.i is grouped.contact_i  # no copy of the model's arrays
    assert st_plain.contacts.i is not plain.contact_i  # a sorted copy
    st_plain.step(3000)
    st_grouped.step(3000)
    for a, b in zip(_state(st_plain), _state(st_grouped)):
        assert np.array_equal(a, b, equal_nan=True)
    assert np.array_equal(st_plain.overlaps()[order], st_grouped.overlaps())


def test_beads_far_from_the_pulse_stay_asleep_and_cost_no_block():
    m = build_model(chain(2000), mode="2d")
    st = Stepper(m, 2e-8).step(2000)
    on = st.blocks.bead_on
    # the striker and the first ~tens of beads are awake; most blocks are off
    assert on.sum() < 0.1 * len(on)
    assert np.all(st.beads.disp[st.beads.awake == 0] == 0.0)


def test_frozen_beads_leave_the_leading_pulse_of_a_chain_unchanged():
    G = chain(400)
    full = simulate(G, mode="2d", probes="all")
    quick = simulate(G, mode="2d", probes="all", freeze=1e-6)
    assert quick.settings["frozen"] > 100  # behind the front the chain falls quiet
    f, g = full.chain_peaks("source", "exit")[0], quick.chain_peaks("source", "exit")[0]
    assert np.max(np.abs(g / f - 1)) < 1e-6
    assert np.max(np.abs(quick.probe_force - full.probe_force)) < 1e-6 * np.max(full.probe_force)


def test_a_frozen_bead_wakes_when_a_reflected_pulse_reaches_it():
    # a sensor wall at the exit reflects the pulse back through the beads frozen behind the front:
    # they wake and carry it, as in the full run
    G = chain(60)
    first = simulate(G, mode="2d", exit="sensor", probes=None)
    arrival = first.peak_time[first.model.node_bead["exit"]]
    kw = dict(mode="2d", exit="sensor", probes="all", t_end=2.6 * arrival)
    full = simulate(G, **kw)
    quick = simulate(G, freeze=1e-6, **kw)
    assert quick.settings["frozen"] > 10
    col = int(np.flatnonzero(full.probe_beads == full.model.node_bead["source"])[0])
    late = full.probe_t > 2.1 * arrival
    assert np.max(full.probe_force[late, col]) > 1.0  # the reflection came back to the source
    assert np.max(np.abs(quick.probe_force - full.probe_force)) < 1e-6 * np.max(full.probe_force)


def test_freeze_refuses_bad_tolerances_and_rk4():
    from granular_graph.errors import DemOptionError, GranularGraphError

    for bad in (0.0, 1.0, -1e-6, True, "1e-6"):
        with pytest.raises(DemOptionError, match="freeze must be"):
            simulate(chain(10), mode="2d", freeze=bad)
    with pytest.raises(DemOptionError, match="verlet"):
        simulate(chain(10), mode="2d", freeze=1e-6, integrator="rk4")
    with pytest.raises(GranularGraphError, match="positive"):
        Stepper(build_model(chain(10), mode="2d"), 1e-8, freeze=(0.0, 1e-9, 1e-6))


def test_a_run_until_the_exits_stops_once_every_exit_pulse_is_recorded():
    from granular_graph import honeycomb

    G = honeycomb(3, 8, excite="all", lead_beads=8)  # its estimated end time is 1.7x the arrival
    full = simulate(G, mode="2d", probes="exits")
    short = simulate(G, mode="2d", probes="exits", until="exits")
    exits = [full.model.node_bead[x] for x in G if G.out_degree(x) == 0]
    assert short.steps < full.steps and short.t_end == pytest.approx(short.steps * short.dt)
    assert short.settings["until"] == "exits"
    # the exits' leading pulses are those of the full run, bit for bit (the same steps, up to the stop)
    assert np.array_equal(short.peak_force[exits], full.peak_force[exits])
    assert np.array_equal(short.peak_time[exits], full.peak_time[exits])
    assert np.all(short.peak_time[exits] <= short.t_end)


def test_until_refuses_other_values():
    from granular_graph.errors import DemOptionError

    with pytest.raises(DemOptionError, match="until must be"):
        simulate(chain(10), mode="2d", until="exit")


def test_the_performance_report_section_formats_every_figure():
    from validation.dem_performance.run import summary

    res = {"load": 1.0, "chain": {m: {"ns": 4.0, "amp_err": 7e-6} for m in ("2d", "3d")},
           "awake": {"2d": 6.0, "3d": 8.0},
           "lammps": {m: {"lammps_ns": 40.0, "ours_ns": 4.0, "ratio": 10.0} for m in ("2d", "3d")},
           "threads": {m: {"beads": 100_000, "ns_1": 6.0, "ns_2": 3.3, "speedup": 1.8, "identical": True}
                       for m in ("2d", "3d")},
           "batch": {m: {"single_s": 2.0, "batch_s": 1.0} for m in ("2d", "3d")},
           "freeze": {"chain": {"beads": 10, "frozen": 3, "leading_max_rel": 0.0, "traces_max_rel": 1e-9,
                                "wall_full_s": 1.0, "wall_frozen_s": 0.5}},
           "scale": [{"beads": 1000, "graph_cpu": 0.01, "validate_cpu": 0.01, "build_model_cpu": 0.01,
                      "setup_cpu": 0.01, "model_bytes": 1.6e5, "stepper_bytes": 1.7e5,
                      "resident_bytes": 2.9e5}],
           "big": None,
           "profile": {"chain": {"kick + drift": 1.0, "contacts": 4.0, "channels": 1.0, "walls": 0.0, "kick": 1.0,
                                 "trackers": 1.0, "fused": 2.5, "whole step": 7.5}}}
    text = summary(res)
    assert "| contacts | 4.00 (50 %) |" in text and "2.50 (apart: 3.00)" in text and "| 7.50 |" in text
    assert "10.00x" in text and "1.80x" in text and "2.00x" in text and "| 1,000 |" in text and "| 170 | 290 |" in text
