"""Cost of the calibrated level: the pass on a warm cache against the theory's, and a library build.

Run:  python validation/benchmarks/calibrated_speed.py [--cache DIR]

1. ``propagate`` on a compiled scene (paper network N = 6, 35 degrees, 6-bead branches), theory
   against calibrated (best of 5 x 200 calls): the issue's bound is 2x.
2. Compiling at the calibrated level on a warm library (in memory) and from the disk cache.
3. Building the library for the paper-network family at one angle (N = 1..6 share their
   junctions) from nothing, in a fresh directory: the issue's bound is 30 s.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

if not __package__:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from granular_graph.calibration import JunctionLibrary  # noqa: E402
from granular_graph.compile import compile_scene  # noqa: E402
from granular_graph.propagation import propagate  # noqa: E402
from granular_graph.topologies import paper_network  # noqa: E402


def best(f, n=200, reps=5) -> float:
    out = []
    for _ in range(reps):
        t = time.perf_counter()
        for _ in range(n):
            f()
        out.append((time.perf_counter() - t) / n)
    return min(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", help="an existing library (default: build one in a fresh directory)")
    args = ap.parse_args()
    cache = args.cache or tempfile.mkdtemp(prefix="gg-junctions-")
    lib = JunctionLibrary(cache)
    t = time.perf_counter()
    for n in range(1, 7):
        compile_scene(paper_network(n, 35.0, 6), "calibrated", lib)
    build = time.perf_counter() - t
    print(f"library for paper_network(N = 1..6, 35 deg, 6-bead): {build:.1f} s; {lib.stats.describe()}")
    G = paper_network(6, 35.0, 6)
    theory, cal = compile_scene(G), compile_scene(G, "calibrated", lib)
    a, b = best(lambda: propagate(theory)), best(lambda: propagate(cal))
    print(f"propagate, compiled N = 6: theory {a * 1e3:.3f} ms, calibrated {b * 1e3:.3f} ms ({b / a:.2f}x)")
    c0 = best(lambda: compile_scene(G), n=20)
    c1 = best(lambda: compile_scene(G, "calibrated", lib), n=20)
    c2 = best(lambda: compile_scene(G, "calibrated", JunctionLibrary(cache)), n=5)
    print(f"compile N = 6: theory {c0 * 1e3:.2f} ms; calibrated, library in memory {c1 * 1e3:.2f} ms, "
          f"from the disk cache {c2 * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
