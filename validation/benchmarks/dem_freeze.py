"""Quiet beads frozen behind the front: their error on the leading pulses and the trains, and the time saved.

Run:  python validation/benchmarks/dem_freeze.py [--tol 1e-6] [--json]

Every scene runs twice with :func:`granular_graph.dem.simulate`, in full and with ``freeze=tol``
(beads whose leading pulse is recorded, whose overlaps stay below tol x the pulse's overlap and whose
speed would not move them by as much over the run are put back to sleep until a contact closes on
them).  Reported per scene:

* the largest relative error of any bead's leading-pulse peak (the quantity every comparison with
  the analytic pass reads), over the beads the full run detects;
* the largest error of the probe traces (every bead's particle force over time: the trains, the
  reflections), relative to the largest force of the run;
* how many beads froze, and both wall times.

The issue's rule: freezing is on by default only if the error stays below 1e-6 on the validation
scenes.  The scenes: a 2000-bead chain, a chain whose sensor wall sends the pulse back through the
frozen beads, the seed's long-branch networks N = 4 and 6, a honeycomb lit on its whole left side.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def scenes():
    from granular_graph import honeycomb
    from granular_graph.topologies import chain, paper_network

    yield "chain 2000, 2d", chain(2000), dict(mode="2d")
    yield "chain 60 + sensor reflection, 2d", chain(60), dict(mode="2d", exit="sensor", reflect=True)
    yield "paper network N=4, 16 beads, 2d", paper_network(4, branch_beads=16), dict(mode="2d")
    yield "paper network N=6, 16 beads, 3d", paper_network(6, branch_beads=16), dict(mode="3d")
    yield "honeycomb 3 x 8 plane, 2d", honeycomb(3, 8, excite="all", lead_beads=8), dict(mode="2d")


def compare(G, tol: float, mode: str, exit: str = "free", reflect: bool = False) -> dict:
    from granular_graph.dem import simulate

    kw = dict(mode=mode, exit=exit, probes="all")
    if reflect:  # long enough for the pulse to come back to the source through the frozen beads
        first = simulate(G, mode=mode, exit=exit, probes=None)
        kw["t_end"] = 2.6 * first.peak_time[first.model.node_bead["exit"]]
    full = simulate(G, **kw)
    quick = simulate(G, freeze=tol, **kw)
    ok = np.isfinite(full.peak_force)
    lead = float(np.max(np.abs(quick.peak_force[ok] / full.peak_force[ok] - 1))) if ok.any() else 0.0
    missing = int(np.sum(ok != np.isfinite(quick.peak_force)))
    trains = float(np.max(np.abs(quick.probe_force - full.probe_force)) / np.max(full.probe_force))
    return {"beads": int(full.model.n_beads), "frozen": int(quick.settings["frozen"]), "leading_max_rel": lead,
            "detections_changed": missing, "traces_max_rel": trains, "wall_full_s": full.wall_time_s,
            "wall_frozen_s": quick.wall_time_s}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tol", type=float, default=1e-6)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    print(f"freeze = {args.tol:g}: errors against the full run")
    print(f"{'scene':36} {'beads':>6} {'frozen':>7} {'leading':>9} {'traces':>9} {'full s':>7} {'frozen s':>8}")
    rows = {}
    for name, G, kw in scenes():
        r = compare(G, args.tol, **kw)
        rows[name] = r
        print(f"{name:36} {r['beads']:>6} {r['frozen']:>7} {r['leading_max_rel']:>9.1e} {r['traces_max_rel']:>9.1e} "
              f"{r['wall_full_s']:>7.2f} {r['wall_frozen_s']:>8.2f}")
    worst = max(max(r["leading_max_rel"], r["traces_max_rel"]) for r in rows.values())
    print(f"\nlargest error {worst:.1e}: {'below' if worst < 1e-6 else 'above'} the 1e-6 rule for on-by-default")
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
