"""Time the analytic pass.

Run:  python validation/benchmarks/propagate_timing.py [--repeat 2000]

Reports, for the seed's paper network (short branches, 35 degrees), the time per call of
  * ``propagate(G)``: validation + compilation + the leading pass,
  * ``compile_scene(G)`` alone,
  * ``propagate(scene)`` on a compiled scene, leading pulses only and with trailing trains,
as the best of several rounds of ``--repeat`` calls (best-of removes scheduler noise).
"""

from __future__ import annotations

import argparse
import platform
import timeit

from granular_graph.propagation import compile_scene, propagate
from granular_graph.topologies import paper_network


def best(stmt, repeat: int, rounds: int = 5) -> float:
    return min(timeit.repeat(stmt, number=repeat, repeat=rounds)) / repeat


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=2000)
    args = p.parse_args()
    print(f"python {platform.python_version()} on {platform.machine()}, best of 5 rounds")
    print(f"{'N':>3} {'edges':>6} {'propagate(G) ms':>16} {'compile ms':>11} {'leading ms':>11} {'trailing ms':>12} {'pulses':>7}")
    for n in (2, 4, 6, 10, 20, 40):
        G = paper_network(n)
        scene = compile_scene(G)
        reps = max(10, args.repeat // (n * n // 4 + 1))
        full = best(lambda: propagate(G), reps)
        comp = best(lambda: compile_scene(G), reps)
        lead = best(lambda: propagate(scene), reps)
        trail = best(lambda: propagate(scene, leading_only=False), max(3, reps // 10))
        pulses = propagate(scene, leading_only=False).n_pulses
        print(f"{n:>3} {G.number_of_edges():>6} {full * 1e3:>16.3f} {comp * 1e3:>11.3f} {lead * 1e3:>11.3f} "
              f"{trail * 1e3:>12.3f} {pulses:>7}")


if __name__ == "__main__":
    main()
