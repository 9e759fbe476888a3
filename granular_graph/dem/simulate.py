r"""Run a scene bead by bead.

Contract
--------
:func:`simulate` compiles the scene (:mod:`~granular_graph.dem.geometry`),
chooses the time step and the end time, integrates with the numba kernels and
returns a frozen :class:`DemResult`.  Only what the scene needs is modelled:
beads and walls of its chains, the probes asked for, and a run that ends once
the slowest exit has seen its leading pulse.

Time step
    The shortest Hertz contact time of the scene, for a head-on collision of
    two of its bodies at the expected peak relative velocity v (the larger of
    the striker velocity and the analytic pass's largest peak bead velocity),
    :math:`t_c = 2.9432\,\delta_m / v` with :math:`\delta_m = (5\mu v^2/4K)^{2/5}`
    (mu the reduced mass; a wall has infinite mass), divided by ``safety``
    (default 1000 steps per contact, which holds the relative energy error of velocity
    Verlet below 1e-6).  A ``dt`` above ``t_c / 10`` cannot resolve a
    contact and is refused with the largest safe value.

End time
    The analytic arrival time at the slowest exit (plus the extension beads and
    the injection offset), times 1.1, plus three pulse durations there.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..errors import GranularGraphError
from ..materials import VEROCLEAR, Bead, Material
from ..propagation import propagate
from ..solitary import peak_particle_velocity, pulse_duration, wave_speed
from . import kernels
from .geometry import DemModel, build_model

__all__ = ["DemResult", "simulate", "contact_time", "discrete_wave_profile", "INTEGRATORS"]

INTEGRATORS = {"verlet": kernels.VERLET, "rk4": kernels.RK4}
MIN_STEPS_PER_CONTACT = 10
DEFAULT_SAFETY = 1000.0


def contact_time(reduced_mass, stiffness, velocity):
    """Duration of a head-on Hertz collision, 2.9432 delta_m / v (s).

    Examples
    --------
    >>> round(contact_time(1.75e-3, 7.05e9, 0.44) * 1e6, 2)   # two 9.5 mm steel beads at 0.44 m/s
    34.42
    """
    delta_m = (1.25 * np.asarray(reduced_mass) * np.asarray(velocity) ** 2 / np.asarray(stiffness)) ** 0.4
    t = 2.9432 * delta_m / np.asarray(velocity)
    return float(t) if np.ndim(t) == 0 else t


@dataclass(frozen=True)
class DemResult:
    """Result of :func:`simulate`.

    Attributes
    ----------
    model : DemModel
        The arrays that were integrated (initial state).
    peak_force, peak_time : ndarray, shape (n,)
        Per bead, the peak particle force (N) of its leading pulse and when (s);
        NaN where no pulse crossed the detection threshold.
    probe_beads : ndarray of int
        Beads whose particle force was recorded; ``probe_t`` (s) and
        ``probe_force`` (N, shape (len(probe_t), len(probe_beads))) hold it.
    energy_t, energy : ndarray
        Total energy (kinetic + contact potentials, J) over time.
    final_pos, final_vel : ndarray, shape (n, 3)
        Bead centres and velocities at ``t_end``.
    dt, t_end : float
    steps : int
    wall_time_s : float
    integrator : str
    """

    model: DemModel
    graph: nx.DiGraph
    peak_force: np.ndarray
    peak_time: np.ndarray
    probe_beads: np.ndarray
    probe_t: np.ndarray
    probe_force: np.ndarray
    energy_t: np.ndarray
    energy: np.ndarray
    final_pos: np.ndarray
    final_vel: np.ndarray
    dt: float
    t_end: float
    steps: int
    wall_time_s: float
    integrator: str
    settings: dict = field(default_factory=dict)

    @property
    def bead_steps_per_s(self) -> float:
        return self.model.n_beads * self.steps / self.wall_time_s if self.wall_time_s > 0 else math.inf

    @property
    def max_relative_energy_drift(self) -> float:
        """max |E(t) - E(0)| / E(0) over the recorded energies."""
        e0 = self.energy[0]
        return float(np.max(np.abs(self.energy - e0)) / e0)

    def node_peak(self, node) -> tuple[float, float]:
        """(peak force N, time s) of the leading pulse at a junction bead."""
        i = self.model.node_bead[node]
        return float(self.peak_force[i]), float(self.peak_time[i])

    def chain_peaks(self, u, v) -> tuple[np.ndarray, np.ndarray]:
        """Peak forces and times of the leading pulse along chain ``u -> v``'s beads."""
        idx = self.model.chain_beads[u, v]
        return self.peak_force[idx], self.peak_time[idx]

    def exits_table(self) -> list[dict]:
        """Per exit: node, pos, r, the seed's amplitude over its exit segment (N) and the
        peak time at the exit bead (s, DEM clock)."""
        from .analysis import exit_amplitude

        rows = []
        for n, data in self.graph.nodes(data=True):
            if data["kind"] == "exit":
                rows.append({"node": str(n), "pos": [float(c) for c in data["pos"]], "r": data.get("r"),
                             "amplitude": _finite(exit_amplitude(self, n)),
                             "time": _finite(self.node_peak(n)[1])})
        return rows

    def chains_table(self) -> list[dict]:
        """Per chain: the seed's amplitude and the leading pulse's peak times at its first
        and last bead (junction beads for a chain of no beads)."""
        from .analysis import chain_amplitude

        rows = []
        for (u, v), idx in self.model.chain_beads.items():
            if len(idx):
                first, last = self.peak_time[idx[0]], self.peak_time[idx[-1]]
            else:
                first, last = self.node_peak(u)[1], self.node_peak(v)[1]
            rows.append({"u": str(u), "v": str(v), "amplitude": _finite(chain_amplitude(self, u, v)),
                         "t_first": _finite(first), "t_last": _finite(last)})
        return rows

    def to_dict(self) -> dict:
        """The JSON document of ``granular-graph dem --json``."""
        return {
            "exits": self.exits_table(),
            "chains": self.chains_table(),
            "energy": {"initial": float(self.energy[0]), "max_relative_drift": self.max_relative_energy_drift},
            "steps": self.steps,
            "dt": self.dt,
            "beads": self.model.n_beads,
            "wall_time_s": self.wall_time_s,
            "bead_steps_per_s": self.bead_steps_per_s,
            "mode": self.model.mode,
            "integrator": self.integrator,
            "t_end": self.t_end,
        }

    def write(self, path) -> None:
        """Write the result to a netCDF (classic) file: per-bead peaks and labels, probe
        histories, energy, and the run's figures as global attributes."""
        from .io import write_netcdf

        write_netcdf(self, path)

    def source_time(self) -> float:
        """Peak time of the leading pulse at the (earliest) source bead: the analytic t = 0."""
        return float(min(self.peak_time[self.model.node_bead[s]] for s, k in self.graph.nodes(data="kind")
                         if k == "source"))


def _widen(a):
    """(n, 2) arrays of a 2d run back to (n, 3), z = 0."""
    return a.copy() if a.shape[1] == 3 else np.column_stack([a, np.zeros(len(a))])


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


@functools.lru_cache(maxsize=16)
def discrete_wave_profile(bead: Bead, half_width: int = 8):
    """The exact discrete solitary wave of ``bead``, for injecting it.

    A 60-bead 1D chain (no walls) is struck and integrated with the kernels
    (velocity Verlet, 2000 steps per contact); when the wave's peak sits on bead
    35 its beads ``35 + half_width`` (front) to ``35 - half_width`` are read.

    Returns
    -------
    overlaps : ndarray, shape (2 half_width,)
        Overlap of each consecutive pair, front first (m).
    velocities : ndarray, shape (2 half_width + 1,)
        Bead velocities along the chain, front first (m/s).
    amplitude : float
        Particle force (N) of that wave.
    """
    n, peak_bead, v0 = 60, 35, 0.44
    m, r = bead.mass, bead.radius
    from ..materials import bead_bead_stiffness

    k = bead_bead_stiffness(bead, bead)
    ci = np.arange(n - 1, dtype=np.int64)
    contacts = (ci, ci + 1, np.full(n - 1, k), np.full(n - 1, 2 * r),
                np.column_stack([np.full(n - 1, 2 * r), np.zeros(n - 1)]), np.zeros(n - 1))
    walls = (np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros((n, 2)), np.zeros(n))
    dt = float(contact_time(0.5 * m, k, v0)) / 2000.0

    def integrate(steps):
        x = np.zeros((n, 2))
        v = np.zeros((n, 2))
        v[0, 0] = v0
        st = _State(n, np.full(n, 1e-30), 2)
        kernels.forces(x, *contacts, *walls, st.force, st.absf)
        _run_chunk(kernels.VERLET, steps, dt, 0.0, x, v, np.full(n, 1 / m), np.full(n, m), contacts,
                   walls, st, np.zeros(0, np.int64), 0, None, 0, None, 0)
        return x, v, st

    speed = wave_speed(bead, 40.0)
    _, _, st = integrate(int(1.3 * peak_bead * bead.diameter / speed / dt))
    steps = int(round(st.tpeak[peak_bead] / dt))
    x, v, st2 = integrate(steps)
    idx = np.arange(peak_bead + half_width, peak_bead - half_width - 1, -1)
    overlaps = x[idx[1:], 0] - x[idx[:-1], 0]  # displacements: the bead behind has moved further
    overlaps = np.maximum(overlaps, 0.0)
    return overlaps, v[idx, 0].copy(), float(math.sqrt(st.peak2[peak_bead]))


class _State:
    """Work arrays of one run."""

    def __init__(self, n, thr2, dim=3):
        self.force = np.zeros((n, dim))
        self.absf = np.zeros((n, dim))
        self.f2 = np.zeros(n)
        self.thr2 = thr2
        self.state = np.zeros(n, dtype=np.int8)
        self.peak2 = np.zeros(n)
        self.tpeak = np.full(n, np.nan)
        self.left2 = np.zeros(n)
        self.right2 = np.full(n, -1.0)
        self.prev2 = np.zeros(n)
        self.awake = None

    def wake(self, pos, vel, contacts, walls):
        """On first use, wake every bead that moves, is displaced or feels a force at the start."""
        if self.awake is None:
            moving = np.any(vel != 0.0, axis=1) | np.any(self.force != 0.0, axis=1) | np.any(pos != 0.0, axis=1)
            self.awake = moving.astype(np.uint8)


def _run_chunk(method, steps, dt, t0, pos, vel, inv_mass, mass, contacts, walls, st, probes, probe_stride,
               probe_out, energy_stride, energy_out, step0, counters=None):
    if probe_out is None:
        probe_out = np.zeros((0, max(1, len(probes))))
    if energy_out is None:
        energy_out = np.zeros(0)
    if counters is None:
        counters = (np.zeros(1, np.int64), np.zeros(1, np.int64))
    st.wake(pos, vel, contacts, walls)
    return kernels.run(method, steps, dt, t0, pos, vel, inv_mass, mass, *contacts, *walls,
                       st.force, st.absf, st.f2, st.thr2, st.state, st.peak2, st.tpeak, st.left2, st.right2,
                       st.prev2, probes, probe_stride, probe_out, counters[0], energy_stride, energy_out,
                       counters[1], step0, st.awake)


def _refined_peaks(st: _State, dt: float):
    """Peak values and times refined by a parabola through the samples around each peak."""
    p = np.sqrt(st.peak2)
    l = np.sqrt(np.maximum(st.left2, 0.0))
    r = np.sqrt(np.maximum(st.right2, 0.0))
    ok = (st.state > 0) & (st.right2 >= 0.0)
    curv = l - 2 * p + r
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(ok & (curv < 0), 0.5 * (l - r) / curv, 0.0)
    off = np.clip(off, -0.5, 0.5)
    peak = np.where(st.state > 0, p - 0.25 * (l - r) * off, np.nan)
    t = np.where(st.state > 0, st.tpeak + off * dt, np.nan)
    return peak, t


def simulate(
    G: nx.DiGraph,
    *,
    mode: str = "3d",
    integrator: str = "verlet",
    dt: float | None = None,
    t_end: float | None = None,
    striker_velocity: float | None = None,
    amplitude: float | None = None,
    source: str = "striker",
    exit: str = "free",
    wall: Material = VEROCLEAR,
    sensor: Material | None = None,
    extension_beads: int = 5,
    corner_backing: bool = True,
    probes="exits",
    probe_stride: int | None = None,
    energy_samples: int = 200,
    safety: float = DEFAULT_SAFETY,
    threshold: float = 0.2,
    progress: bool | None = None,
) -> DemResult:
    """Simulate the scene ``G`` with the DEM.

    Parameters
    ----------
    G : networkx.DiGraph
        A valid scene.
    mode, source, exit, wall, sensor, extension_beads, corner_backing, striker_velocity, amplitude
        As in :func:`~granular_graph.dem.geometry.build_model`.
    integrator : {"verlet", "rk4"}
        Velocity Verlet (one force evaluation a step) or classical RK4 (four).
    dt : float, optional
        Time step (s); default ``t_c / safety`` (module docstring).
    t_end : float, optional
        End time (s); default from the analytic arrival at the slowest exit.
    probes : "exits", "all", or a list of node ids
        Beads whose particle force is recorded at every ``probe_stride`` steps
        (default: about 20 samples per pulse duration).
    energy_samples : int
        How many times the total energy is recorded over the run.
    threshold : float
        A bead's leading pulse is its first peak above this fraction of the
        analytic leading amplitude on its chain.
    progress : bool, optional
        Show a progress bar (default: on a terminal, for runs longer than ~3 s).

    Examples
    --------
    >>> from granular_graph.topologies import chain
    >>> res = simulate(chain(20), mode="2d")
    >>> f, _ = res.chain_peaks("source", "exit")
    >>> bool(abs(f[10:].mean() / 48.7 - 1) < 0.03)
    True
    """
    if integrator not in INTEGRATORS:
        raise GranularGraphError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    model = build_model(G, mode=mode, wall=wall, source=source, striker_velocity=striker_velocity,
                        amplitude=amplitude, exit=exit, sensor=sensor, extension_beads=extension_beads,
                        corner_backing=corner_backing)
    excitation = _excitation(amplitude, striker_velocity)
    analytic = propagate(G, **excitation)
    n = model.n_beads
    # Expected leading amplitude of every bead, for the detection thresholds and the time step.
    expected = np.full(n, np.nan)
    for e, idx in model.chain_beads.items():
        expected[idx] = analytic.chains[e][0].amplitude
    for node, i in model.node_bead.items():
        arriving = [analytic.chains[p, node][0].amplitude for p in G.predecessors(node)]
        expected[i] = min(arriving) if arriving else analytic.incident[node][0]
    for i, lab in enumerate(model.labels):
        if lab[0] in ("striker", "ghost"):
            expected[i] = analytic.incident[lab[1]][0]
        elif lab[0] == "extension":
            expected[i] = analytic.exit(lab[1]).amplitude
    bead_of = model.beads
    v_peak = max(float(np.max(np.linalg.norm(model.vel, axis=1))),
                 max(peak_particle_velocity(bead_of[i], expected[i]) for i in range(n)))
    tc = _shortest_contact_time(model, max(v_peak, 1e-300))
    if dt is None:
        dt = tc / safety
    elif not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise GranularGraphError(f"dt must be a finite number > 0 (s), got {dt!r}")
    elif dt > tc / MIN_STEPS_PER_CONTACT:
        raise GranularGraphError(
            f"dt = {dt:.3g} s cannot resolve a contact: the shortest contact lasts {tc:.3g} s; "
            f"use dt <= {tc / MIN_STEPS_PER_CONTACT:.3g} s ({MIN_STEPS_PER_CONTACT} steps per contact)"
        )
    if t_end is None:
        t_end = _end_time(G, model, analytic, bead_of)
    elif not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise GranularGraphError(f"t_end must be a finite number > 0 (s), got {t_end!r}")
    steps = max(1, int(math.ceil(t_end / dt * (1.0 - 1e-12))))  # t_end = k dt gives k steps, not k + 1
    probe_idx = _probe_beads(G, model, probes)
    if probe_stride is None:
        tau = min(pulse_duration(bead_of[i], expected[i]) for i in probe_idx) if len(probe_idx) else t_end
        probe_stride = max(1, int(tau / dt / 20))
    n_probe = steps // probe_stride if len(probe_idx) else 0
    energy_stride = max(1, steps // max(1, energy_samples))
    pos, vel, contacts, walls = model.kernel_arrays()  # pos: displacements from model.pos
    st = _State(n, (threshold * expected) ** 2, pos.shape[1])
    inv_mass = 1.0 / model.mass
    probe_out = np.zeros((n_probe, max(1, len(probe_idx))))
    energy_out = np.zeros(steps // energy_stride + 1)
    counters = (np.zeros(1, np.int64), np.zeros(1, np.int64))
    kernels.forces(pos, *contacts, *walls, st.force, st.absf)
    e0 = kernels.energy(pos, vel, model.mass, *contacts, *walls)
    method = INTEGRATORS[integrator]
    # A zero-step call compiles (or loads from the cache) the kernel, so the timing below is the run's.
    _run_chunk(method, 0, dt, 0.0, pos, vel, inv_mass, model.mass, contacts, walls, st, probe_idx,
               probe_stride if len(probe_idx) else 0, probe_out, energy_stride, energy_out, 0, counters)
    start = time.perf_counter()
    chunk = max(1, min(steps, 2000))
    bar = None
    done, t = 0, 0.0
    while done < steps:
        k = min(chunk, steps - done)
        t = _run_chunk(method, k, dt, t, pos, vel, inv_mass, model.mass, contacts, walls, st, probe_idx,
                       probe_stride if len(probe_idx) else 0, probe_out, energy_stride, energy_out, done,
                       counters)
        done += k
        elapsed = time.perf_counter() - start
        if bar is None and done < steps and _want_progress(progress, elapsed * steps / done):
            bar = _progress_bar(steps)
        if bar is not None:
            bar.update(k)
        chunk = max(1, min(steps - done, int(0.2 * done / max(elapsed, 1e-9)) or 1))  # ~0.2 s a chunk
    if bar is not None:
        bar.close()
    wall_time = time.perf_counter() - start
    peak, tpeak = _refined_peaks(st, dt)
    n_e = int(counters[1][0])
    return DemResult(
        model=model,
        graph=G,
        peak_force=peak,
        peak_time=tpeak,
        probe_beads=probe_idx,
        probe_t=np.arange(1, int(counters[0][0]) + 1) * probe_stride * dt,
        probe_force=probe_out[: int(counters[0][0]), : len(probe_idx)],
        energy_t=np.concatenate([[0.0], np.arange(1, n_e + 1) * energy_stride * dt]),
        energy=np.concatenate([[e0], energy_out[:n_e]]),
        final_pos=model.pos + _widen(pos),
        final_vel=_widen(vel),
        dt=float(dt),
        t_end=float(steps * dt),
        steps=steps,
        wall_time_s=wall_time,
        integrator=integrator,
        settings={**model.settings, "excitation": excitation, "safety": safety, "threshold": threshold, "contact_time": tc,
                  "probe_stride": probe_stride, "energy_stride": energy_stride},
    )


def _excitation(amplitude, striker_velocity) -> dict:
    """The analytic pass's excitation for this run ({}: each source's own)."""
    if amplitude is not None:
        return {"amplitude": amplitude}
    if striker_velocity is not None:
        return {"striker_velocity": striker_velocity}
    return {}


def _shortest_contact_time(model: DemModel, v: float) -> float:
    mi, mj = model.mass[model.contact_i], model.mass[model.contact_j]
    tc = [np.min(contact_time(mi * mj / (mi + mj), model.contact_k, v))] if len(mi) else []
    if len(model.wall_bead):
        tc.append(np.min(contact_time(model.mass[model.wall_bead], model.wall_k, v)))
    tc.append(np.min(contact_time(model.mass, model.channel_k, v)))  # every bead's channel walls
    return float(min(tc))


def _end_time(G, model, analytic, bead_of) -> float:
    worst = 0.0
    for row in analytic.exits:
        i = model.node_bead[row.node]
        t = row.time
        if model.settings["exit"] == "extend":
            t += model.settings["extension_beads"] * bead_of[i].diameter / wave_speed(bead_of[i], row.amplitude)
        worst = max(worst, 1.1 * t + 3 * pulse_duration(bead_of[i], row.amplitude))
    n_ghost = sum(1 for lab in model.labels if lab[0] == "ghost")
    if n_ghost:
        src = next(lab[1] for lab in model.labels if lab[0] == "ghost")
        i = model.node_bead[src]
        # an injected wave starts on ghost beads upstream of its source
        speed = wave_speed(bead_of[i], analytic.incident[src][0])
        worst += (n_ghost // len(analytic.incident)) * bead_of[i].diameter / speed
    return worst


def _probe_beads(G, model, probes) -> np.ndarray:
    if isinstance(probes, str) and probes == "exits":
        nodes = [n for n, k in G.nodes(data="kind") if k == "exit"]
    elif isinstance(probes, str) and probes == "all":
        return np.arange(model.n_beads, dtype=np.int64)
    elif probes is None:
        nodes = []
    else:
        nodes = list(probes)
        for n in nodes:
            if n not in model.node_bead:
                raise GranularGraphError(f"probe {n!r} is not a node of the scene; give node ids, 'exits' or 'all'")
    return np.array([model.node_bead[n] for n in nodes], dtype=np.int64)


def _want_progress(progress, expected_total_s) -> bool:
    if progress is not None:
        return bool(progress)
    return expected_total_s > 3.0 and sys.stderr.isatty()


def _progress_bar(total):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency; keep runs going without it
        return None
    return tqdm(total=total, unit="step", unit_scale=True, file=sys.stderr, leave=False)
