"""Time the symbolic derivations, and measure how well the derived formulas agree with the numbers.

Run:  python validation/benchmarks/symbolic_timing.py [--repeat 3]

Each "from scratch" timing runs in a fresh Python process (so no sympy cache or lru_cache helps), after
``import sympy`` and ``import granular_graph.symbolic``, which are timed apart:

  * coefficients + laws: the solitary-wave relations, the seed's three collisions, the general split
    (k = 1, 2) and merge (k = 1, 2, 3) with their energy/momentum checks, and the network laws;
  * the general three-way split solved symbolically with its checks (not needed by the rest; reported apart);
  * per-exit forms of the N = 8 paper network, with their validity intervals (from scratch: it derives
    the coefficients it needs), and again with the derivations already cached;
  * rendering docs/theory.md.

Agreement: the derived T_S, T_C, T_M against the seed's formulas evaluated with mpmath (0..89.9 deg), and
the per-exit log amplitudes of the N = 8 forms against the analytic pass (30..45 deg).  Target: each
derivation under 10 s.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys

CHILD = r"""
import json, sys, time
t0 = time.perf_counter(); import sympy; t1 = time.perf_counter()
import granular_graph.symbolic as gs; t2 = time.perf_counter()
what = sys.argv[1]
if what == "laws":
    gs.wave_relations(); gs.seed_derivations()
    for k in (1, 2): gs.general_split(k)
    for k in (1, 2, 3): gs.general_merge(k)
    gs.network_laws()
elif what == "split3":
    gs.general_split(3)
elif what == "exits8":
    from granular_graph.topologies import paper_network
    gs.exit_forms(paper_network(8, alpha_deg=35.0))
elif what == "theory":
    from granular_graph.symbolic.theory import render_theory
    render_theory()
t3 = time.perf_counter()
print(json.dumps({"import_sympy": t1 - t0, "import_pkg": t2 - t1, "run": t3 - t2}))
"""


def fresh(what: str) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, what], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def agreement() -> dict:
    import math

    import mpmath as mp
    import numpy as np

    from granular_graph.propagation import propagate
    from granular_graph.symbolic import ALPHA, F_I, coefficients, exit_forms, to_numeric
    from granular_graph.topologies import paper_network

    mp.mp.dps = 30
    worst = 0.0
    for name, expr in coefficients().items():
        f = to_numeric(expr, [ALPHA])
        for deg in np.linspace(0.0, 89.9, 300):
            c = mp.cos(mp.radians(deg))
            ref = {"T_S": (2 * c / (2 * c**2 + 1)), "T_C": c, "T_M": (4 * c / (2 * c**2 + 1))}[name] ** (mp.mpf(6) / 5)
            worst = max(worst, abs(f(math.radians(deg)) / float(ref) - 1.0))
    forms = exit_forms(paper_network(8, alpha_deg=35.0), validity=False)
    logs = {f.node: to_numeric(f.log_amplitude, [F_I, ALPHA]) for f in forms.exits}
    worst_exit = 0.0
    import timeit

    for deg in np.linspace(30.0, 45.0, 16):
        res = propagate(paper_network(8, alpha_deg=float(deg)), amplitude=1.0)
        for row in res.exits:
            worst_exit = max(worst_exit, abs(logs[row.node](1.0, math.radians(deg)) - row.log_amplitude)
                             / abs(row.log_amplitude))
    grid = np.radians(np.linspace(30.0, 45.0, 10_000))
    middle = logs["exit.4"]
    per_point = min(timeit.repeat(lambda: middle(1.0, grid), number=20, repeat=5)) / 20 / grid.size
    return {"coefficients_vs_mpmath_max_rel": worst, "exit_logs_vs_pass_max_rel": worst_exit,
            "lambdified_exit_form_s_per_angle": per_point}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3, help="fresh processes per timing (the median is reported)")
    args = p.parse_args()
    print(f"python {platform.python_version()} on {platform.machine()}, median of {args.repeat} fresh processes")
    print(f"{'derivation':<44} {'import sympy s':>15} {'import pkg s':>13} {'derive s':>9}")
    labels = {"laws": "coefficients + laws (from scratch)", "split3": "general 3-way split, symbolic (apart)",
              "exits8": "per-exit forms, N = 8, with validity", "theory": "docs/theory.md rendering"}
    for what, label in labels.items():
        runs = [fresh(what) for _ in range(args.repeat)]
        med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
        print(f"{label:<44} {med['import_sympy']:>15.2f} {med['import_pkg']:>13.2f} {med['run']:>9.2f}")
    import time

    from granular_graph.symbolic import coefficients, exit_forms, network_laws
    from granular_graph.topologies import paper_network

    coefficients(), network_laws()
    t = time.perf_counter()
    exit_forms(paper_network(8, alpha_deg=35.0))
    print(f"{'per-exit forms, N = 8, derivations cached':<44} {'':>15} {'':>13} {time.perf_counter() - t:>9.2f}")
    agree = agreement()
    print(f"derived T_S, T_C, T_M vs the seed's formulas (mpmath), 0..89.9 deg: max rel error "
          f"{agree['coefficients_vs_mpmath_max_rel']:.2e}")
    print(f"N = 8 per-exit log amplitudes vs the analytic pass, 30..45 deg: max rel error "
          f"{agree['exit_logs_vs_pass_max_rel']:.2e}")
    print(f"a lambdified exit form costs {agree['lambdified_exit_form_s_per_angle'] * 1e9:.1f} ns per angle (10^4 angles)")


if __name__ == "__main__":
    main()
