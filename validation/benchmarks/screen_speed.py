"""Designs per second of screen() on the paper network N = 6, and the speed-up of workers.

Run:  python validation/benchmarks/screen_speed.py [--designs 1024]

Each design is built from its spec, validated, compiled and passed (the scalar
path of screen(); the batched pass of granular_graph.batch is benchmarked in
batch_speed.py).  Timed in-process, then with 1 and 2 local worker processes.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

from granular_graph.screening import screen

BASE = {"network": {"builder": "paper_network", "levels": 6, "branch_beads": 16}}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--designs", type=int, default=1024)
    args = p.parse_args()
    vary = {"alpha_deg": {"start": 30.0, "stop": 45.0, "num": args.designs}}
    screen(BASE, {"alpha_deg": [35.0]})
    t = time.perf_counter()
    screen(BASE, vary)
    inproc = time.perf_counter() - t
    print(f"in-process: {args.designs / inproc:,.0f} designs/s")
    rates = {}
    for n in (1, 2):
        with ProcessPoolExecutor(n) as pool:
            screen(BASE, {"alpha_deg": [35.0, 36.0]}, executor=pool, chunk=1)  # start the workers
            t = time.perf_counter()
            screen(BASE, vary, executor=pool, chunk=64)
            rates[n] = args.designs / (time.perf_counter() - t)
        print(f"{n} worker process(es): {rates[n]:,.0f} designs/s")
    print(f"speed-up from 1 to 2 workers: {rates[2] / rates[1]:.2f}x")


if __name__ == "__main__":
    main()
