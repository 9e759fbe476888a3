"""Can an analytic correction for overlapping pulses close the short-branch gap?

Run:  python validation/speed_accuracy/overlap_probe.py

The leading pass's error against the DEM grows on short (6-bead) chains because
unequal pulses reach a merge less than a pulse duration apart and interact.
Two corrections at such merges are measured against the DEM exits of the paper
networks N = 2..6 (3d, exits extended, 300 steps per contact):

* ``full``: recombine the two unequal pulses with the quasi-particle collision
  (coefficients.merge_velocity_ratio with V_2/V_1 = (F_2/F_1)^(5/6));
* ``weighted``: the same, weighted by the overlap 1 - dt/duration, the rest as
  the seed's corner fallback;

beside the seed's rule itself (``seed``).  The speed/accuracy case
(``run.py``) runs :func:`errors` against its own DEM reference and reports the
numbers; this script prints them against its own DEM runs.
"""
import math

import numpy as np

from granular_graph import coefficients as coef
from granular_graph.materials import DEFAULT_BEAD as bead
from granular_graph.solitary import log_wave_speed, pulse_width, striker_amplitude

MODES = ("seed", "full", "weighted")


def dem_exits(nb: int, n: int) -> np.ndarray:
    """The DEM's leading amplitudes at the exits (seed's measure), run here."""
    from granular_graph.dem import simulate
    from granular_graph.dem.analysis import exit_amplitude
    from granular_graph.topologies import paper_network

    r = simulate(paper_network(n, branch_beads=nb), exit="extend", extension_beads=5, safety=300)
    return np.array([exit_amplitude(r, f"exit.{j}") for j in range(n + 1)])


def lattice_exits(levels, nb, mode):
    """Leading amplitudes at the exits of the paper network (35 degrees, ``nb`` beads per chain,
    a 0.44 m/s striker): leading + trailing pulses on the lattice (two pulses per chain at most),
    merged by the rule ``mode`` (one of :data:`MODES`)."""
    a = math.radians(35.0); d = bead.diameter
    off = log_wave_speed(bead, 0.0); lw = math.log(pulse_width(bead))
    lts, ltc, ltm = coef.log_split(a), coef.log_corner(a), coef.log_recombine(a)
    Ld, Lh = (nb+1)*d, (nb+1)*d
    def tr(t, lf, L): return t + math.exp(math.log(L) - off - lf/6)
    lf0 = math.log(striker_amplitude(bead, 0.44))
    S = [(lf0, tr(0, lf0, 11*d))]
    for k in range(1, levels+1):
        B = [(lf+lts, tr(t, lf+lts, Ld)) for lf, t in S]
        nodes = []
        for j in range(k+1):
            ins = []
            if j >= 1: ins.append(B[j-1])
            if j <= k-1: ins.append(B[j])
            if len(ins) == 1:
                lf, t = ins[0]; nodes.append((lf+ltc, t)); continue
            (f1, t1), (f2, t2) = sorted(ins, key=lambda p: (p[1], -p[0]))
            tau = math.exp(lw - off - f1/6)
            if abs(f1-f2) <= 1e-6 and t2-t1 <= 0.1*tau:
                nodes.append((f1+ltm, t2)); continue
            dt = (t2-t1)/tau
            if mode == "seed" or dt >= 1.0:
                nodes.append((f1+ltc, t1)); continue
            v2 = math.exp((f2-f1)*5/6)
            vt = coef.merge_velocity_ratio([a, -a], velocity_ratios=[1.0, v2])
            lrec = 1.2*math.log(vt)
            w = 1.0 if mode == "full" else max(0.0, 1.0 - dt)
            nodes.append((f1 + w*lrec + (1-w)*ltc, t1 + w*(t2-t1)))
        if k < levels:
            S = [(lf, tr(t, lf, Lh)) for lf, t in nodes]
        else:
            return np.array([math.exp(lf) for lf, t in nodes])

def errors(dem: dict, mode: str) -> dict:
    """Median and max relative error, over every exit, of the lattice under merge rule ``mode``
    against DEM exit amplitudes: ``dem[nb][levels]`` is the array of exit.0 .. exit.N of the
    network with ``nb`` beads per chain; one ``{"median", "max"}`` per ``nb``."""
    out = {}
    for nb, by_level in dem.items():
        errs = np.concatenate([np.abs(lattice_exits(n, nb, mode) / np.asarray(f) - 1) for n, f in by_level.items()])
        out[nb] = {"median": float(np.median(errs)), "max": float(np.max(errs))}
    return out


def main() -> None:
    dem = {nb: {n: dem_exits(nb, n) for n in range(2, 7)} for nb in (6, 16)}
    for mode in MODES:
        for nb, e in errors(dem, mode).items():
            print(mode, nb, "median %.3f max %.3f" % (e["median"], e["max"]))


if __name__ == "__main__":
    main()
