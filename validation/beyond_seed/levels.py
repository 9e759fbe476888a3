"""Every fast level against the DEM on every class: per-exit errors, per-class median and max, costs.

Run:  python validation/beyond_seed/levels.py [--quick] [--class NAME ...] [--cache DIR]

The DEM of each case (:mod:`validation.beyond_seed.scenes`) is the reference.  Errors are
``analytic / DEM - 1`` of the leading-pulse amplitude at every exit above 2 % of the case's
largest exit (the issue's measure).  The calibrated level's junction library is built with
the same DEM settings as the reference (mode, exits, walls, backing) in ``--cache`` (default
a fresh temporary directory, so the build cost is measured).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from granular_graph.calibration import CalibrationSettings, JunctionLibrary  # noqa: E402
from granular_graph.compile import compile_scene  # noqa: E402
from granular_graph.dem import simulate  # noqa: E402
from granular_graph.dem.analysis import exit_amplitude  # noqa: E402
from granular_graph.propagation import propagate  # noqa: E402
from validation.beyond_seed.scenes import cases  # noqa: E402

LEVELS = ("theory", "calibrated")
FLOOR = 0.02


def settings_of(dem: dict) -> CalibrationSettings:
    keep = {k: dem[k] for k in ("mode", "exit", "corner_backing", "extension_beads", "wall") if k in dem}
    return CalibrationSettings(**keep)


def run(quick: bool = False, classes=None, cache=None, out=print) -> dict:
    cache = cache or tempfile.mkdtemp(prefix="gg-junctions-")
    libs: dict = {}
    per_class: dict = defaultdict(lambda: defaultdict(list))
    costs: dict = defaultdict(float)
    flags: dict = defaultdict(lambda: defaultdict(int))  # counts, and "missed_exits": the misses by name
    rows = []
    for case in cases(quick):
        if classes and case.cls not in classes:
            continue
        G = case.graph
        t = time.perf_counter()
        ref = simulate(G, expected=propagate(G), progress=False, **case.dem)
        costs["dem"] += time.perf_counter() - t
        fd = {r.node: exit_amplitude(ref, r.node) for r in compile_scene(G).exits}
        big = max(fd.values())
        line = [f"{case.label:34s}"]
        for level in LEVELS:
            kw = {}
            if level == "calibrated":
                st = settings_of(case.dem)
                lib = libs.setdefault(st, JunctionLibrary(cache, st))
                kw = {"coefficients": "calibrated", "library": lib}
            t = time.perf_counter()
            scene = compile_scene(G, **kw)
            res = propagate(scene)
            costs[level] += time.perf_counter() - t
            errs = [res.exit(n).amplitude / f - 1 for n, f in fd.items() if f >= FLOOR * big]
            per_class[case.cls][level].extend(errs)
            for n, f in fd.items():
                if f >= FLOOR * big:
                    e, bound = abs(res.exit(n).amplitude / f - 1), res.exit(n).expected_error
                    flags[level]["exits"] += 1
                    flags[level]["flagged"] += bool(res.exit(n).flags)
                    if e > max(bound, 0.10):  # a >10 % error beyond its stated bound
                        flags[level]["missed"] += 1
                        flags[level].setdefault("missed_exits", []).append(f"{case.label} {n} ({level}: error "
                                                                          f"{e:.1%}, bound {bound:.1%})")
                    flags[level]["false_alarm"] += bool(res.exit(n).flags) and e < 0.05
            worst = max(errs, key=abs)
            line.append(f"{level} worst {worst:+7.1%}")
            rows.append((case.label, case.cls, level, worst))
        out("  ".join(line))
        sys.stdout.flush()
    out("\nclass                 " + "  ".join(f"{lv:>24s}" for lv in LEVELS))
    summary = {}
    for cls, by in per_class.items():
        cells = []
        for level in LEVELS:
            e = [abs(x) for x in by[level]]
            summary[cls, level] = (statistics.median(e), max(e), len(e))
            cells.append(f"median {statistics.median(e):5.1%} max {max(e):6.1%}")
        out(f"{cls:20s}  " + "  ".join(f"{c:>24s}" for c in cells))
    for level in LEVELS:
        f = flags[level]
        out(f"flags, {level}: {f['exits']} exits, {f['flagged']} flagged, {f['missed']} with a >10 % error beyond "
            f"their expected error, {f['false_alarm']} flagged with an error below 5 %")
        for m in f.get("missed_exits", []):
            out(f"  missed: {m}")
    build = {str(k): v.stats.describe() for k, v in libs.items()}
    out(f"\ncosts: DEM references {costs['dem']:.1f} s; theory passes {costs['theory']:.2f} s; calibrated "
        f"passes incl. library build {costs['calibrated']:.1f} s")
    for k, v in libs.items():
        out(f"library {k.mode} exit={k.exit} backing={k.corner_backing}: {v.stats.describe()}")
    return {"rows": rows, "summary": summary, "costs": dict(costs), "build": build,
            "flags": {k: dict(v) for k, v in flags.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--class", dest="classes", action="append")
    ap.add_argument("--cache")
    args = ap.parse_args()
    run(args.quick, args.classes, args.cache)


if __name__ == "__main__":
    main()
