"""Measure the constants of the exact discrete solitary wave of a Hertz chain.

An independent reference for ``granular_graph.solitary``: a 1D chain of
identical beads (point masses, Hertz contacts, no tension) hit by an identical
striker, integrated with scipy's DOP853 at tight tolerance.  It imports nothing
from granular_graph except to print the comparison at the end.

Run:  python validation/solitary_wave/measure.py  [--beads 70] [--rtol 1e-12]

Prints, per striker velocity, the particle force (mean of a bead's two contact
forces, peak over time, refined by a bounded scalar search), the peak contact
force F_m, their ratio, the wave speed from peak times, and the striker's final
velocity.  The ratio and the speed over the long-wave V_s are amplitude
independent (a scaling symmetry of the Hertz chain), which the two striker
velocities check.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

STEEL = {"E": 200e9, "nu": 0.28, "rho": 7800.0, "D": 0.0095}


def measure(n_beads: int = 70, v0: float = 0.44, rtol: float = 1e-12, probes=None, E=STEEL["E"],
            nu=STEEL["nu"], rho=STEEL["rho"], D=STEEL["D"]) -> dict:
    """Integrate the chain and measure the wave on the ``probes`` beads (default the middle third)."""
    m = rho * math.pi * D**3 / 6.0
    K = E * math.sqrt(D) / (3.0 * (1.0 - nu**2))  # identical spheres: E sqrt(2R) / (3(1 - nu^2))
    n = n_beads + 1  # index 0 is the striker

    def rhs(_t, y):
        x, v = y[:n], y[n:]
        f = K * np.maximum(x[:-1] - x[1:], 0.0) ** 1.5
        a = np.zeros(n)
        a[:-1] -= f
        a[1:] += f
        return np.concatenate([v, a / m])

    c = math.sqrt(2.0 * E / (math.pi * rho * (1.0 - nu**2)))
    y0 = np.zeros(2 * n)
    y0[n] = v0
    t_end = 1.2 * n_beads * D / (0.5 * c * (v0 / c) ** 0.2)  # generous: V_s ~ c (v/c)^(1/5)
    sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=1e-6 * rtol * D, dense_output=True)
    ts = np.linspace(0.0, t_end, 20 * n_beads * 50)
    x = sol.sol(ts)[:n]
    contact = K * np.maximum(x[:-1] - x[1:], 0.0) ** 1.5  # contact j is between bead j and j+1

    def force(t, j, particle):
        xx = sol.sol(t)[:n]
        f = K * np.maximum(xx[:-1] - xx[1:], 0.0) ** 1.5
        return 0.5 * (f[j - 1] + f[j]) if particle else f[j]

    def peak(series, j, particle):
        k = int(np.argmax(series))
        r = minimize_scalar(lambda t: -force(t, j, particle), bounds=(ts[k - 1], ts[k + 1]),
                            method="bounded", options={"xatol": 1e-14})
        return -r.fun, r.x

    probes = list(range(n_beads // 3, 2 * n_beads // 3)) if probes is None else list(probes)
    part, cont, times = [], [], []
    for j in probes:
        fp, tp = peak(0.5 * (contact[j - 1] + contact[j]), j, True)
        fc, _ = peak(contact[j], j, False)
        part.append(fp)
        cont.append(fc)
        times.append(tp)
    part, cont = np.array(part), np.array(cont)
    speed = np.polyfit(times, np.array(probes) * D, 1)[0]
    fm = cont.mean()
    long_wave = 2.0 / math.sqrt(5.0) * c * (fm / (K * D**1.5)) ** (1.0 / 6.0)
    return {
        "particle_force": part.mean(),
        "particle_force_spread": part.std() / part.mean(),
        "contact_force": fm,
        "ratio": float(np.mean(part / cont)),
        "speed": speed,
        "speed_over_long_wave": speed / long_wave,
        "striker_final_over_v0": sol.sol(t_end)[n] / v0,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--beads", type=int, default=70)
    p.add_argument("--rtol", type=float, default=1e-12)
    args = p.parse_args()
    rows = {v: measure(args.beads, v, args.rtol) for v in (0.44, 0.88)}
    for v, r in rows.items():
        print(f"v0 = {v} m/s: " + ", ".join(f"{k} = {val:.9g}" for k, val in r.items()))
    print(f"amplitude ratio 0.88/0.44 = {rows[0.88]['particle_force'] / rows[0.44]['particle_force']:.9f}"
          f"  (2^(6/5) = {2 ** 1.2:.9f})")
    from granular_graph import solitary
    from granular_graph.materials import DEFAULT_BEAD

    r = rows[0.44]
    print(f"package constants: PARTICLE_TO_CONTACT = {solitary.PARTICLE_TO_CONTACT}, "
          f"DISCRETE_SPEED_RATIO = {solitary.DISCRETE_SPEED_RATIO}")
    model = solitary.striker_amplitude(DEFAULT_BEAD, 0.44)
    print(f"striker model 0.44 m/s: {model:.4f} N vs discrete {r['particle_force']:.4f} N "
          f"({100 * (model / r['particle_force'] - 1):+.2f} %), seed 48.7 N ({100 * (model / 48.7 - 1):+.2f} %)")
    v = solitary.wave_speed(DEFAULT_BEAD, r["particle_force"])
    print(f"wave_speed at the discrete amplitude: {v:.4f} m/s vs measured {r['speed']:.4f} m/s "
          f"({100 * (v / r['speed'] - 1):+.4f} %)")


if __name__ == "__main__":
    main()
