"""Designs per second of the batched leading pass (paper network N = 6), single process.

Run:  python validation/benchmarks/batch_speed.py

* geometry-distinct designs: 16,384 designs whose scenes differ (16 angles x
  1,024 source amplitudes given per design, so no scaling shortcut applies);
  the pass alone, and the compile cost of distinct geometries;
* a grid of 16 angles x 62,500 incident amplitudes (1e6 designs), which the
  pass evaluates once per geometry and scales exactly (Hertz chains are
  scale-free: F -> k F, t -> k^(-1/6) t);
* the scalar pass for comparison.
"""

from __future__ import annotations

import time

import numpy as np

from granular_graph.batch import propagate_batch, stack
from granular_graph.propagation import compile_scene, propagate
from granular_graph.topologies import paper_network


def main() -> None:
    angles = np.linspace(30.0, 45.0, 16)
    compile_scene(paper_network(6))  # warm: the first call pays the imports (scipy.spatial for the overlap check)
    t = time.perf_counter()
    scenes = [compile_scene(paper_network(6, alpha_deg=float(a))) for a in angles]
    compile_s = (time.perf_counter() - t) / len(angles)
    batch = stack(scenes * 1024)  # 16,384 designs, one row each
    amps = np.tile(np.linspace(1.0, 100.0, 1024), 16)
    propagate_batch(batch, amplitude=amps[:batch.size])  # warm
    t = time.perf_counter()
    res = propagate_batch(batch, amplitude=amps[: batch.size])
    per_row = time.perf_counter() - t
    print(f"one row per design ({batch.size} designs): {batch.size / per_row:,.0f} designs/s "
          f"({1e6 * per_row / batch.size:.2f} us each); compiling a distinct geometry costs {1e3 * compile_s:.2f} ms")
    small = stack(scenes)
    grid = np.linspace(1.0, 100.0, 62_500)
    propagate_batch(small, amplitude=grid[:100])
    t = time.perf_counter()
    res = propagate_batch(small, amplitude=grid)
    grid_s = time.perf_counter() - t
    print(f"16 angles x 62,500 amplitudes ({res.log_amplitude.shape[0]:,} designs): "
          f"{res.log_amplitude.shape[0] / grid_s:,.0f} designs/s")
    G = paper_network(6)
    sc = compile_scene(G)
    t = time.perf_counter()
    for _ in range(2000):
        propagate(sc)
    scalar = (time.perf_counter() - t) / 2000
    print(f"scalar pass on a compiled scene: {1 / scalar:,.0f} designs/s ({1e3 * scalar:.3f} ms each)")


if __name__ == "__main__":
    main()
