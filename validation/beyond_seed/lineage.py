"""Diagnosis: follow the leading pulse chain by chain, DEM against the analytic pass.

Run:  python validation/beyond_seed/lineage.py [--quick] [--class NAME ...]

For every case of :mod:`validation.beyond_seed.scenes`: the DEM (the reference) and the
leading pass on the same scene; per junction, in topological order, the seed's segment
amplitude of the leading pulse on every chain in and out, in the DEM and the pass, and the
junction's *local* error -- the pass's ratio out/in over the DEM's, so that errors made
upstream cancel.  The first junction whose local error exceeds 5 % is where the two part.
At a merge it also prints the pulses' arrival offset (the pass's, over the first pulse's
duration) and their amplitude ratio in the DEM.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from granular_graph.calibration import JunctionLibrary  # noqa: E402
from granular_graph.compile import FanOut, Merge, compile_scene  # noqa: E402
from granular_graph.dem import simulate  # noqa: E402
from granular_graph.dem.analysis import chain_amplitude, exit_amplitude  # noqa: E402
from granular_graph.engine import SPEED  # noqa: E402
from granular_graph.propagation import propagate  # noqa: E402
from validation.beyond_seed.scenes import cases  # noqa: E402

PART = 0.05


def lineage(case, out=print, library=None) -> dict:
    G = case.graph
    scene = compile_scene(G) if library is None else compile_scene(G, "calibrated", library)
    a = propagate(scene)
    t0 = time.perf_counter()
    d = simulate(G, expected=propagate(G), **case.dem)
    wall = time.perf_counter() - t0
    amp_a = {e: a.leading(*e).amplitude for e in scene.edges}
    amp_d = {e: chain_amplitude(d, *e) for e in scene.edges}
    first = None
    worst_local = 0.0
    out(f"\n## {case.label}  ({d.model.n_beads} beads, DEM {wall:.1f} s)")
    out("junction  kind    in: DEM / pass (N)            out: DEM / pass (N)          local err  note")
    for rec in scene.records:
        if isinstance(rec, FanOut):
            ins, outs = [rec.chain_in], list(rec.chains_out)
        elif isinstance(rec, Merge):
            ins, outs = list(rec.chains_in), [rec.chain_out]
        else:
            continue
        ein, eout = [scene.edges[i] for i in ins], [scene.edges[o] for o in outs]
        note = ""
        if isinstance(rec, Merge):
            lead = a.leading
            arr = sorted((lead(*e).t_end, lead(*e).amplitude, e) for e in ein)
            tau = math.exp(scene.log_duration[scene.edges.index(arr[0][2])] - SPEED * math.log(arr[0][1]))
            dts = [(x[0] - arr[0][0]) / tau for x in arr[1:]]
            fd = sorted((amp_d[e] for e in ein), reverse=True)
            note = "dt/tau " + ",".join(f"{x:.2f}" for x in dts) + "  DEM F2/F1 " + \
                   ",".join(f"{x / fd[0]:.2f}" for x in fd[1:])
            # the pass's in-amplitude of a merge: the largest incoming (what its leading pulse starts from)
            in_d, in_a = max(amp_d[e] for e in ein), max(amp_a[e] for e in ein)
        else:
            in_d, in_a = amp_d[ein[0]], amp_a[ein[0]]
        locs = [(amp_a[e] / in_a) / (amp_d[e] / in_d) - 1.0 for e in eout]
        loc = max(locs, key=abs)
        worst_local = max(worst_local, abs(loc))
        if first is None and abs(loc) > PART:
            first = (rec.node, type(rec).__name__, loc)
            note = "<- first part " + note
        out(f"{str(rec.node):9s} {rec.kind if isinstance(rec, FanOut) else 'merge':6s}  "
            + " ".join(f"{amp_d[e]:6.2f}/{amp_a[e]:6.2f}" for e in ein).ljust(30) + " "
            + " ".join(f"{amp_d[e]:6.2f}/{amp_a[e]:6.2f}" for e in eout).ljust(30)
            + f" {loc:+7.1%}  {note}")
    exits = []
    for rec in scene.exits:
        fd, fa = exit_amplitude(d, rec.node), a.exit(rec.node).amplitude
        exits.append((str(rec.node), fd, fa))
    big = max(x[1] for x in exits)
    worst = max((x for x in exits if x[1] >= 0.02 * big), key=lambda x: abs(x[2] / x[1] - 1))
    out("exits: " + "  ".join(f"{n} {fd:.2f}/{fa:.2f} ({fa / fd - 1:+.1%})" for n, fd, fa in exits))
    out(f"worst exit {worst[0]}: DEM {worst[1]:.2f} N, pass {worst[2]:.2f} N ({worst[2] / worst[1] - 1:+.1%}); "
        f"first part: {first}; worst local junction error {worst_local:.1%}")
    return {"label": case.label, "first": first, "worst_exit": worst, "worst_local": worst_local, "dem_s": wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--class", dest="classes", action="append")
    ap.add_argument("--label", action="append", help="only the cases of these labels")
    ap.add_argument("--calibrated", metavar="CACHE", help="the calibrated level, its library in CACHE")
    args = ap.parse_args()
    for case in cases(args.quick):
        if args.classes and case.cls not in args.classes or args.label and case.label not in args.label:
            continue
        lib = None
        if args.calibrated:
            from validation.beyond_seed.levels import settings_of
            lib = JunctionLibrary(args.calibrated, settings_of(case.dem))
        lineage(case, library=lib)
        sys.stdout.flush()


if __name__ == "__main__":
    main()
