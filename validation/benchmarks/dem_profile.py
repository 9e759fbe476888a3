"""Where a velocity Verlet step of the DEM spends its time: each pass of the kernel timed alone.

Run:  python validation/benchmarks/dem_profile.py [--reps 300]

numba kernels are opaque to Python profilers, so this times the passes the step is made of
(``granular_graph.dem.kernels``), each called ``reps`` times on a copy of a stepper's state in the
middle of a run, one thread:

* ``kick + drift``: the first half kick, the drift and the cleared accumulators;
* ``contacts``: the bead-bead forces, colour after colour;
* ``channels`` and ``walls``: every bead's channel, the single walls (backings, sensors);
* ``kick``, ``trackers``: the second half kick and the leading-pulse trackers;
* ``fused``: what the step runs instead of ``kick``, ``trackers`` and the next ``kick + drift``
  between two steps that record nothing, one pass.

Scenes: the 2000-bead chain of dem_speed.py (2d and 3d, the pulse half way; its state fits in
the cache) and a 1e6-bead chain with every bead awake (2d; its state streams from memory every
step).  Printed: ns per bead-step of each pass (over every bead of the scene) and of a whole
step (``Stepper.step``), and each pass's share of the sum.  A pass's cost depends on the state
(a pressed contact costs two square roots and two divisions, an open one a few multiplications),
which is why the passes are timed on a state of the real run, not on zeros.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numba  # noqa: E402
import numpy as np  # noqa: E402

from granular_graph.dem import Stepper, build_model, kernels as K  # noqa: E402
from granular_graph.topologies import chain  # noqa: E402
from validation.benchmarks.dem_parallel import awake_chain  # noqa: E402


def _copy(st: Stepper):
    """Copies of the bundles a pass writes (the stepper's own state stays as it is)."""
    b = st.beads
    beads = K.Beads(*(np.array(a, copy=True) for a in b))
    trackers = K.Trackers(*(np.array(a, copy=True) for a in st.trackers))
    blk = K.Blocks(*(np.array(a, copy=True) for a in st.blocks))
    return beads, trackers, blk


def passes(st: Stepper, reps: int) -> dict:
    """ns per bead-step of each pass of the step, timed alone on copies of ``st``'s state."""
    beads, trackers, blk = _copy(st)
    u, vel, inv_mass, _, force, absf, awake, dforce = beads
    n, dim = u.shape
    nd = n * dim
    pf, vf, ff, af = u.reshape(nd), vel.reshape(nd), force.reshape(nd), absf.reshape(nd)
    df = dforce.reshape(dforce.shape[0] * dim)
    hm = K.half_kicks(inv_mass, st.dt, dim)
    law, c, w, ch = st.law, st.contacts, st.walls, st.channels
    damped = law is not None and law.damping != K.ELASTIC
    on, nbb = blk.bead_on, len(blk.bead_on)
    w2 = np.zeros(1)
    todo = {
        "kick + drift": (_rep_kick_drift, (pf, vf, ff, af, df, hm, st.dt, damped, dim, on, nbb)),
        "contacts": (_rep_contacts, (u, vel, law, c, force, absf, awake, dforce, blk)),
        "channels": (_rep_channels, (u, vel, law, ch, force, absf, awake, dforce, on)),
        "walls": (_rep_walls, (u, vel, law, w, force, absf, awake, dforce)),
        "kick": (_rep_kick, (vf, ff, df, hm, damped, dim, on, nbb)),
        "trackers": (_rep_trackers, (absf, awake, trackers, st.time, on, nbb)),
        "fused": (_rep_fused, (pf, vf, ff, af, df, hm, st.dt, damped, dim, on, nbb, absf, awake, trackers, st.time,
                               w2)),
    }
    out = {}
    for name, (f, args) in todo.items():
        f(1, *args)  # compiles the loop (outside the timing)
        t = time.perf_counter()
        f(reps, *args)  # the loop runs in the kernel: no Python dispatch between calls
        out[name] = 1e9 * (time.perf_counter() - t) / (reps * n)
    t = time.perf_counter()
    st.step(reps)
    out["whole step"] = 1e9 * (time.perf_counter() - t) / (reps * n)
    return out


# Each pass called reps times from compiled code, so that numba's dispatch from Python (tens of
# microseconds for the bundles' types) is not in the timing.
@numba.njit
def _rep_kick_drift(reps, pf, vf, ff, af, df, hm, dt, damped, dim, on, nbb):
    for _ in range(reps):
        K._kick_drift(pf, vf, ff, af, df, hm, dt, damped, dim, on, 0, nbb)


@numba.njit
def _rep_contacts(reps, u, vel, law, c, force, absf, awake, dforce, blk):
    for _ in range(reps):
        for k in range(blk.first.shape[0] - 1):
            K._contact_blocks(u, vel, law, c, force, absf, awake, dforce, blk, blk.first[k], blk.first[k + 1])


@numba.njit
def _rep_channels(reps, u, vel, law, ch, force, absf, awake, dforce, on):
    for _ in range(reps):
        K._channel_blocks(u, vel, law, ch, force, absf, awake, dforce, on, 0, on.shape[0])


@numba.njit
def _rep_walls(reps, u, vel, law, w, force, absf, awake, dforce):
    for _ in range(reps):
        K._single_walls(u, vel, law, w, force, absf, awake, dforce)


@numba.njit
def _rep_kick(reps, vf, ff, df, hm, damped, dim, on, nbb):
    for _ in range(reps):
        K._kick(vf, ff, df, hm, damped, dim, on, 0, nbb)


@numba.njit
def _rep_trackers(reps, absf, awake, trackers, t, on, nbb):
    for _ in range(reps):
        K._trackers(absf, awake, trackers, t, on, 0, nbb)


@numba.njit
def _rep_fused(reps, pf, vf, ff, af, df, hm, dt, damped, dim, on, nbb, absf, awake, trackers, t, w2):
    for _ in range(reps):
        K._kick_track_drift(pf, vf, ff, af, df, hm, dt, damped, dim, on, 0, nbb, absf, awake, trackers, t, w2)


PARTS = ("kick + drift", "contacts", "channels", "walls", "kick", "trackers")
"""The passes of one velocity Verlet step, in the order the kernel runs them."""


def scenes(big: bool = True):
    from granular_graph.dem import simulate

    for mode in ("2d", "3d"):
        G = chain(2000)
        plan = simulate(G, mode=mode, safety=150, t_end=1e-9, probes=None)  # dem_speed's time step
        st = Stepper(build_model(G, mode=mode), plan.dt)
        st.step(81_000)  # the pulse about half way along the chain (dem_speed's run: 162,190 steps)
        yield f"2000-bead chain, {mode}, pulse half way ({int(np.count_nonzero(st.beads.awake))} beads awake)", st
    if not big:
        return
    st = Stepper(awake_chain(1_000_000, "2d"), 2e-7, thresholds=1.0)
    st.step(20)
    yield "1e6-bead chain, 2d, every bead awake", st


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=300)
    args = p.parse_args()
    numba.set_num_threads(1)
    for title, st in scenes():
        reps = args.reps if st.model.n_beads < 10**5 else max(3, args.reps // 30)
        r = passes(st, reps)
        total = sum(r[k] for k in PARTS)
        print(f"\n{title}: {st.model.n_beads:,} beads, {reps} calls a pass, ns per bead-step")
        for k in PARTS:
            print(f"  {k:14s} {r[k]:7.3f}  {100 * r[k] / total:5.1f} %")
        print(f"  {'sum':14s} {total:7.3f}")
        unfused = r["kick"] + r["trackers"] + r["kick + drift"]
        print(f"  {'fused':14s} {r['fused']:7.3f}  (kick + trackers + kick + drift alone: {unfused:.3f})")
        print(f"  {'whole step':14s} {r['whole step']:7.3f}")


if __name__ == "__main__":
    main()
