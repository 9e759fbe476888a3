"""DEM on both cores: cost per bead-step on 1 and 2 threads against bead count, and the crossover.

Run:  python validation/benchmarks/dem_parallel.py [--sizes 5000,20000,100000] [--steps 400] [--json]

* Straight chains with every bead awake (the worst case for the serial path, the best for threads),
  in 2d and 3d: velocity Verlet through :class:`granular_graph.dem.Stepper`, ``steps`` steps, best
  of 3, on 1 thread and on 2 (``numba.set_num_threads``), with the contacts stored by colour in both
  (``PARALLEL_BEADS`` lowered for the small sizes), so the two runs do the same arithmetic: their
  states are compared bit for bit.
* The speedup at each size gives the crossover behind ``granular_graph.dem.stepper.PARALLEL_BEADS``
  (scenes of fewer beads run serially).  Target (issue): >= 1.8x on 2 cores at 1e5 beads.

Wall times (``perf_counter``): on a machine shared with other work, 2 threads wait for a core and
the speedup is understated; the figures in docs/validation.md say under what load they were taken.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numba
import numpy as np


def awake_chain(n: int, mode: str, law=None):
    """The model of an n-bead chain with every bead awake (a 1e-12 m/s velocity: physically nothing; the
    stepper copies it): the worst case for the serial path, no sleeping bead to skip."""
    from granular_graph.dem import build_model
    from granular_graph.topologies import chain

    m = build_model(chain(n), mode=mode) if law is None else build_model(chain(n), mode=mode, law=law)
    m.vel[:, 0] = 1e-12
    return m


def awake_chain_cost(n: int, mode: str, threads: int, steps: int):
    """(ns per bead-step, final displacements) of an awake n-bead chain on ``threads`` threads."""
    from granular_graph.dem import Stepper
    from granular_graph.dem import stepper as stepper_module

    saved = stepper_module.PARALLEL_BEADS
    stepper_module.PARALLEL_BEADS = 1  # coloured at every size: 1 and 2 threads do the same sums
    try:
        m = awake_chain(n, mode)
        numba.set_num_threads(threads)
        st = Stepper(m, 2e-7, thresholds=1.0).step(10)
        best = float("inf")
        for _ in range(3):
            t = time.perf_counter()
            st.step(steps)
            best = min(best, time.perf_counter() - t)
        return 1e9 * best / (steps * m.n_beads), st.beads.disp.copy()
    finally:
        stepper_module.PARALLEL_BEADS = saved
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="5000,20000,100000")
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    from granular_graph.dem.stepper import PARALLEL_BEADS

    sizes = [int(float(s)) for s in args.sizes.split(",")]
    top = min(2, numba.config.NUMBA_NUM_THREADS)
    print(f"awake chains, velocity Verlet, {args.steps} steps, best of 3; {top} threads available, "
          f"load average {os.getloadavg()[0]:.1f}; PARALLEL_BEADS = {PARALLEL_BEADS}")
    print(f"{'beads':>8} {'mode':>4} {'1 thread ns':>12} {f'{top} threads ns':>13} {'speedup':>8} {'identical':>9}")
    rows = []
    awake_chain_cost(100, "2d", top, 10)  # compile outside the timings
    awake_chain_cost(100, "3d", top, 10)
    for n in sizes:
        for mode in ("2d", "3d"):
            one, a = awake_chain_cost(n, mode, 1, args.steps)
            two, b = awake_chain_cost(n, mode, top, args.steps)
            same = bool(np.array_equal(a, b))
            rows.append({"beads": n, "mode": mode, "ns_1": one, f"ns_{top}": two, "speedup": one / two,
                         "identical": same})
            print(f"{n:>8} {mode:>4} {one:>12.2f} {two:>13.2f} {one / two:>7.2f}x {str(same):>9}")
    big = [r for r in rows if r["beads"] >= 100_000]
    if big:
        worst = min(r["speedup"] for r in big)
        print(f"\ntarget >= 1.8x on 2 cores at 1e5 beads: {worst:.2f}x ({'met' if worst >= 1.8 else 'missed'})")
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
