"""Ranking: do the fast levels order paper-network designs as the DEM does?

Run:  python validation/beyond_seed/ranking.py [--cache DIR]

42 designs, alpha in {30.5, 35, 40, 45, 50, 55, 60} degrees x branches of {6, 10, 16} beads x
N in {3, 4} (the issue's sweep), the default striker, 3d DEM as the reference.  For the
objectives ``max_exit_amplitude`` and ``middle_exit_amplitude`` (a designer minimises them) and
``exit_spread`` (maximised: the fastest fall-off of log F with |r|), the Spearman rank correlation
of each level with the DEM over the designs, and the regret of the level's pick: the DEM value of
the design the level ranks best, against the DEM's own best.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import numpy as np  # noqa: E402
from scipy.stats import spearmanr  # noqa: E402

from granular_graph.calibration import JunctionLibrary  # noqa: E402
from granular_graph.compile import compile_scene  # noqa: E402
from granular_graph.dem import simulate  # noqa: E402
from granular_graph.dem.analysis import exit_amplitude  # noqa: E402
from granular_graph.propagation import propagate  # noqa: E402
from granular_graph.screening import OBJECTIVES  # noqa: E402
from granular_graph.topologies import paper_network  # noqa: E402

ANGLES = (30.5, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)
BEADS = (6, 10, 16)
LEVELS_N = (3, 4)
GOALS = {"max_exit_amplitude": min, "middle_exit_amplitude": min, "exit_spread": max}


class _Row:
    def __init__(self, node, r, amplitude):
        self.node, self.r, self.amplitude = node, r, amplitude
        self.log_amplitude, self.time = float(np.log(amplitude)), float("nan")


class _Exits:
    """A DEM run's exits in the shape the screening objectives read."""

    def __init__(self, rows):
        self.exits = rows


def run(cache=None, out=print, quick: bool = False) -> dict:
    lib = JunctionLibrary(cache or tempfile.mkdtemp(prefix="gg-junctions-"))
    angles, beads, levels = ((35.0, 45.0, 55.0), (6, 16), (3,)) if quick else (ANGLES, BEADS, LEVELS_N)
    values = {lv: {o: [] for o in GOALS} for lv in ("dem", "theory", "calibrated")}
    labels = []
    t_dem = t_cal = 0.0
    for n in levels:
        for nb in beads:
            for a in angles:
                G = paper_network(n, a, nb)
                theory = propagate(G)
                t = time.perf_counter()
                d = simulate(G, expected=theory, progress=False)
                t_dem += time.perf_counter() - t
                t = time.perf_counter()
                cal = propagate(compile_scene(G, "calibrated", lib))
                t_cal += time.perf_counter() - t
                dem = _Exits([_Row(r.node, r.r, exit_amplitude(d, r.node)) for r in theory.exits])
                for lv, res in (("dem", dem), ("theory", theory), ("calibrated", cal)):
                    for o in GOALS:
                        values[lv][o].append(OBJECTIVES[o](res))
                labels.append(f"N={n} {a:g} deg {nb}-bead")
    summary = {}
    for o, goal in GOALS.items():
        ref = np.array(values["dem"][o])
        best = goal(ref)
        for lv in ("theory", "calibrated"):
            x = np.array(values[lv][o])
            rho = spearmanr(x, ref).statistic
            pick = int(np.argmin(x) if goal is min else np.argmax(x))
            regret = abs(ref[pick] / best - 1)
            summary[o, lv] = (rho, regret, labels[pick])
            out(f"{o:22s} {lv:10s} Spearman {rho:.3f}  pick {labels[pick]:22s} regret {regret:.1%}")
    out(f"{len(labels)} designs; DEM {t_dem:.1f} s; calibrated passes incl. library {t_cal:.1f} s "
        f"({lib.stats.describe()})")
    return {"summary": summary, "values": values, "labels": labels, "dem_s": t_dem, "cal_s": t_cal,
            "library": lib.stats.describe()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache")
    run(ap.parse_args().cache)


if __name__ == "__main__":
    main()
