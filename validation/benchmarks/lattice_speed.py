"""Time the lattice pass of the paper network (level arrays, no graph) and check it against the graph pass.

Run:  python validation/benchmarks/lattice_speed.py [--rounds 5]

Prints, for N = 200 and 2000 levels, the best of ``--rounds`` calls of
``paper_lattice_pass(N)``, and for N = 30 the largest relative difference of its exit
amplitudes and times from ``propagate(paper_network(30))`` with identical path words.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from granular_graph.lattice import paper_lattice_pass
from granular_graph.propagation import propagate
from granular_graph.topologies import paper_network


def best(fn, rounds: int) -> float:
    out = []
    for _ in range(rounds):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return min(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=5)
    args = p.parse_args()
    print(f"python {platform.python_version()} on {platform.machine()}, best of {args.rounds}")
    paper_lattice_pass(20)  # warm
    for n in (200, 2000):
        print(f"N = {n:>5}: {best(lambda: paper_lattice_pass(n), args.rounds):.4f} s")
    n = 30
    lat, res = paper_lattice_pass(n, amplitude=48.7), propagate(paper_network(n), amplitude=48.7)
    amp = np.array([r.log_amplitude for r in res.exits])
    t = np.array([r.time for r in res.exits])
    words = np.array([[r.path["S"], r.path["C"], r.path["M"]] for r in res.exits])
    print(f"N = {n}: max |d log F| = {np.max(np.abs(lat.log_amplitude - amp)):.2e}, "
          f"max relative time difference = {np.max(np.abs(lat.time / t - 1)):.2e}, "
          f"identical words: {bool(np.array_equal(lat.words, words))}")


if __name__ == "__main__":
    main()
