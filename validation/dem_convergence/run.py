"""Convergence and cost of the DEM integrators (velocity Verlet, classical RK4).

Run:  python validation/dem_convergence/run.py

A 24-bead steel chain carrying an injected 40 N solitary wave, integrated to
t = 0.4 ms with k steps; the error is the largest bead-velocity difference at
that time from an RK4 run with 256,000 steps.  Prints error, observed order
(log2 of successive error ratios), wall time, and the cost of each integrator
at equal error (the wall time it needs to reach 1e-6 m/s and 1e-9 m/s,
interpolated in log-log), plus the amplitude error of the leading pulse.
"""

from __future__ import annotations

import numpy as np

from granular_graph.dem import simulate
from granular_graph.topologies import chain

T = 4e-4


def run(integrator, steps):
    return simulate(chain(24), mode="2d", integrator=integrator, dt=T / steps, t_end=T, source="inject",
                    amplitude=40.0, probes=None)


def main() -> None:
    ref = run("rk4", 256_000)
    ref_peak = ref.chain_peaks("source", "exit")[0][14]
    table = {}
    for integrator, counts in (("verlet", [1000, 2000, 4000, 8000, 16000, 32000]),
                               ("rk4", [500, 1000, 2000, 4000, 8000, 16000])):
        rows = []
        for k in counts:
            run(integrator, k)  # warm (compiled) ...
            r = run(integrator, k)  # ... then timed
            err = float(np.abs(r.final_vel - ref.final_vel).max())
            peak_err = abs(r.chain_peaks("source", "exit")[0][14] / ref_peak - 1)
            rows.append((k, err, r.wall_time_s, peak_err))
        table[integrator] = rows
        print(f"\n{integrator}: steps, max velocity error (m/s), order, wall time (s), leading-peak rel. error")
        for i, (k, err, wall, pe) in enumerate(rows):
            order = "" if i == 0 else f"{np.log2(rows[i - 1][1] / err):6.2f}"
            print(f"  {k:>7} {err:12.3e} {order:>6} {wall:10.4f} {pe:12.2e}")
    print("\nwall time to reach a given velocity error (log-log; '*' = extrapolated along the last two points):")
    for target in (1e-6, 1e-9):
        parts = []
        for integrator, rows in table.items():
            e = np.log([r[1] for r in rows])
            w = np.log([r[2] for r in rows])
            lt = np.log(target)
            if e.min() <= lt <= e.max():
                order = np.argsort(e)
                parts.append(f"{integrator} {np.exp(np.interp(lt, e[order], w[order])) * 1e3:.2f} ms")
            else:
                slope = (w[-1] - w[-2]) / (e[-1] - e[-2])
                parts.append(f"{integrator} {np.exp(w[-1] + slope * (lt - e[-1])) * 1e3:.2f} ms*")
        print(f"  {target:.0e} m/s: " + ", ".join(parts))

if __name__ == "__main__":
    main()
