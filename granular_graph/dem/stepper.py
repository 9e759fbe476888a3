r"""The public driver of the numba kernels: a :class:`Stepper` advances one model step by step.

Contract
--------
A :class:`Stepper` owns a copy of a :class:`~granular_graph.dem.geometry.DemModel`'s
state and the kernel bundles (:mod:`granular_graph.dem.kernels`), and advances them
with :meth:`Stepper.step`; it never changes the model.  :func:`~granular_graph.dem.simulate`
runs a scene through one, and so do the discrete solitary wave
(:mod:`granular_graph.dem.wave`), the tests and the benchmarks: nothing outside
``dem/`` touches the kernels' argument bundles.

What a stepper records, besides the state:

* per bead, the peak particle force of its **leading pulse** (the first peak
  above the bead's threshold, :meth:`Stepper.leading_peaks`);
* optionally the particle force of ``probes`` every ``probe_stride`` steps, and
  the total energy every ``energy_stride`` steps, up to the capacities given.
"""

from __future__ import annotations

import numba
import numpy as np

from ..errors import GranularGraphError
from . import kernels

__all__ = ["Stepper", "INTEGRATORS", "PARALLEL_BEADS"]

#: Scenes of at least this many beads store their contacts by colour and run velocity Verlet on
#: numba's threads (``numba.set_num_threads``); smaller ones run serially, where starting the
#: threads every step would cost more than they save.  A chosen value: 1e5 awake beads run 1.87x
#: (2d) and 1.97x (3d) faster on 2 threads; validation/benchmarks/dem_parallel.py measures the
#: speedup against size.
PARALLEL_BEADS = 20_000

INTEGRATORS = {"verlet": kernels.VERLET, "rk4": kernels.RK4}


class Stepper:
    """Integrate a DEM model with a fixed time step.

    Parameters
    ----------
    model : DemModel
        The compiled scene (its initial displacements and velocities are copied).
    dt : float
        Time step (s).
    integrator : {"verlet", "rk4"}
        Velocity Verlet (one force evaluation a step) or classical RK4 (four).
    thresholds : float or ndarray, shape (n,)
        Per bead, the particle force (N) above which its leading pulse starts
        (default 0: the first force it feels).
    probes : sequence of int, optional
        Beads whose particle force is recorded every ``probe_stride`` steps, for at
        most ``probe_capacity`` samples.
    energy_stride, energy_capacity : int
        Record the total energy every ``energy_stride`` steps (0: never), at most
        ``energy_capacity`` times.
    freeze : (v_tol, delta_tol, hold), optional
        Put beads behind the front back to sleep (velocity Verlet only): a bead whose
        leading pulse is recorded, whose speed stays below ``v_tol`` (m/s) and whose
        contacts and channel walls overlap by less than ``delta_tol`` (m) for ``hold``
        seconds is frozen where it is, and woken by the next contact that closes on it
        (:func:`~granular_graph.dem.kernels.freeze`).  Off by default.

    Attributes
    ----------
    time : float
        Time reached (s).
    steps : int
        Steps taken.
    frozen : int
        Beads put back to sleep so far (``freeze``).

    Examples
    --------
    >>> from granular_graph.topologies import chain
    >>> from granular_graph.dem import build_model
    >>> st = Stepper(build_model(chain(20), mode="2d"), 2e-8)
    >>> e0 = st.energy()
    >>> st.step(5000).steps, round(st.time * 1e6, 3)       # 100 us
    (5000, 100.0)
    >>> bool(abs(st.energy() / e0 - 1) < 1e-6)              # velocity Verlet conserves it
    True
    >>> float(st.particle_force().max()) > 10.0              # N: the pulse is under way
    True
    """

    def __init__(self, model, dt: float, *, integrator: str = "verlet", thresholds=0.0, probes=(),
                 probe_stride: int = 0, probe_capacity: int = 0, energy_stride: int = 0,
                 energy_capacity: int = 0, freeze=None):
        if integrator not in INTEGRATORS:
            raise GranularGraphError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
        self.model = model
        self.dt = float(dt)
        self.integrator = integrator
        self._method = INTEGRATORS[integrator]
        disp, vel, self.law, self.contacts, self.walls, self.channels = model.kernel_arrays()
        n, dim = disp.shape
        disp, vel = disp.copy(), vel.copy()  # the model keeps its initial state
        damped = self.law is not None and self.law.damping != kernels.ELASTIC
        # the damping part of the forces: none (an empty array) for an elastic law
        force, absf, dforce = np.zeros((n, dim)), np.zeros((n, dim)), np.zeros((n if damped else 0, dim))
        kernels.forces(disp, vel, self.law, self.contacts, self.walls, self.channels, force, absf, dforce)
        # Awake: every bead that moves, is displaced or feels a force at the start; the
        # kernels wake the others as contacts close.
        awake = (np.any(vel != 0.0, axis=1) | np.any(force != 0.0, axis=1)
                 | np.any(disp != 0.0, axis=1)).astype(np.uint8)
        self.beads = kernels.Beads(disp, vel, 1.0 / model.mass, np.ascontiguousarray(model.mass, dtype=float),
                                   force, absf, awake, dforce)
        thr = np.broadcast_to(np.asarray(thresholds, dtype=float), (n,))
        self.trackers = kernels.Trackers(np.ascontiguousarray(thr**2), np.zeros(n, np.int8), np.zeros(n),
                                         np.full(n, np.nan), np.zeros(n), np.full(n, -1.0), np.zeros(n))
        self._order = None  # the model's contact order -> the stepper's (None: the same)
        self._coloured = False
        ptr = np.array([0, len(self.contacts.i)], np.int64)
        if n >= PARALLEL_BEADS and len(self.contacts.i):
            # large enough for threads: the contacts grouped by colour (kernels' notes), whatever the
            # thread count, so that the result does not depend on it; a model built this large has them
            # grouped already (build_model) and is run on its own arrays
            order, ptr = kernels.colour_order(n, self.contacts.i, self.contacts.j)
            self._coloured = True
            if np.any(order != np.arange(len(order))):
                self._order = order
                self.contacts = kernels.Contacts(*(np.ascontiguousarray(a[order]) for a in self.contacts))
        self.blocks = kernels.blocks(awake, self.contacts, ptr)
        probes = np.asarray(probes, dtype=np.int64).reshape(-1)
        self.records = kernels.Records(probes, int(probe_stride) if len(probes) else 0,
                                       np.zeros((int(probe_capacity), max(1, len(probes)))), np.zeros(1, np.int64),
                                       int(energy_stride), np.zeros(int(energy_capacity)), np.zeros(1, np.int64),
                                       np.zeros(1))
        self._freeze = None
        if freeze is not None:
            v_tol, delta_tol, hold = (float(x) for x in freeze)
            if self._method != kernels.VERLET:
                raise GranularGraphError("freeze needs the verlet integrator (rk4 keeps every bead awake)")
            if not (v_tol > 0 and delta_tol > 0 and hold > 0):
                raise GranularGraphError(f"freeze = (v_tol, delta_tol, hold) must be positive, got {freeze!r}")
            hold_steps = max(1, int(round(hold / self.dt)))
            # checked every quarter hold: a bead is frozen within 1.25 hold of falling quiet
            self._freeze = (v_tol**2, delta_tol, hold_steps, max(1, hold_steps // 4), np.zeros(n, np.int64))
        self.frozen = 0
        self.time = 0.0
        self.steps = 0
        self._e0 = self.energy()

    @property
    def threads(self) -> int:
        """Threads the next :meth:`step` runs on: numba's (``numba.get_num_threads()``) for a scene of at
        least :data:`PARALLEL_BEADS` beads integrated by velocity Verlet, else 1."""
        return numba.get_num_threads() if self._coloured and self._method == kernels.VERLET else 1

    def step(self, n: int = 1) -> "Stepper":
        """Advance ``n`` steps (0 compiles or loads the kernel and does nothing); returns the stepper."""
        n = int(n)
        if self._freeze is None:
            self._run(n)
            return self
        v2_tol, delta_tol, hold, every, quiet = self._freeze
        while n > 0:
            k = min(n, every - self.steps % every)  # checks on multiples of `every`, however step() is called
            self._run(k)
            n -= k
            if self.steps % every == 0:
                self.frozen += kernels.freeze(self.beads, self.contacts, self.channels, self.trackers, self.blocks,
                                              quiet, v2_tol, delta_tol, hold, every)
        return self

    def _run(self, n: int) -> None:
        self.time = kernels.run(self._method, n, self.dt, self.time, self.steps, self.beads, self.law,
                                self.contacts, self.walls, self.channels, self.trackers, self.records, self.blocks,
                                self.threads)
        self.steps += n

    @property
    def disp(self) -> np.ndarray:
        """Displacements from ``model.pos`` (m), shape (n, 3) in 3d mode, (n, 2) in 2d mode (live)."""
        return self.beads.disp

    @property
    def vel(self) -> np.ndarray:
        """Velocities (m/s), shaped like :attr:`disp` (live)."""
        return self.beads.vel

    @property
    def pos(self) -> np.ndarray:
        """Bead centres (m), shape (n, 3) (a copy)."""
        return self.model.pos + _widen(self.beads.disp)

    @property
    def force(self) -> np.ndarray:
        """Net force on every bead (N), shaped like :attr:`disp` (live)."""
        return self.beads.force

    def energy(self) -> float:
        """Total energy (J): kinetic + stored contact energies + the work dissipated so far."""
        b = self.beads
        return float(kernels.energy(b.disp, b.vel, b.mass, self.law, self.contacts, self.walls, self.channels)
                     + self.records.dissipated[0])

    @property
    def dissipated(self) -> float:
        """Work the damping forces have absorbed so far (J; 0 for an elastic law)."""
        return float(self.records.dissipated[0])

    def particle_force(self) -> np.ndarray:
        """The seed's particle force F_i of every bead now (N)."""
        out = np.empty(len(self.beads.mass))
        kernels.particle_force(self.beads.absf, out)
        return out

    def wall_forces(self) -> np.ndarray:
        """The normal force (N) of every single wall (the model's ``wall_bead`` order: corner backings and
        sensors) on its bead now, its damping part included; 0 where the wall is open.

        A sensor wall's force is what a force sensor at an exit measures (the seed's ``F_sensor``).

        Examples
        --------
        >>> from granular_graph.topologies import chain
        >>> from granular_graph.dem import build_model
        >>> st = Stepper(build_model(chain(10), mode="2d", exit="sensor"), 3e-8)
        >>> float(st.wall_forces()[0])                   # the pulse has not arrived
        0.0
        >>> round(float(st.step(7450).wall_forces()[0]), 1)  # 223.5 us: the pulse on the sensor (N)
        135.6
        """
        out = np.zeros(len(self.walls.bead))
        kernels.wall_forces(self.beads.disp, self.beads.vel, self.law, self.walls, out)
        return out

    def overlaps(self) -> np.ndarray:
        """Overlap of every bead-bead contact now (m; 0 where open), exact to round-off of its own size."""
        c = self.contacts
        e = self.beads.disp[c.j] - self.beads.disp[c.i]
        q = np.einsum("ij,ij->i", e, 2.0 * c.sep + e)
        d = np.sqrt(c.r * c.r - c.c0 + q)
        out = np.where(q < c.c0, (c.c0 - q) / (c.r + d), 0.0)
        if self._order is not None:  # stored by colour: back to the model's contact order
            back = np.empty_like(out)
            back[self._order] = out
            out = back
        return out

    def recorded(self) -> np.ndarray:
        """Per bead, whether its leading pulse is recorded (its particle force fell below half its peak)."""
        return self.trackers.state == kernels.DONE

    def leading_peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Per bead, the leading pulse's peak particle force (N) and time (s), refined by a parabola
        through the samples around the peak; NaN where no pulse crossed the threshold."""
        tr = self.trackers
        p = np.sqrt(tr.peak2)
        left = np.sqrt(np.maximum(tr.left2, 0.0))
        right = np.sqrt(np.maximum(tr.right2, 0.0))
        ok = (tr.state > 0) & (tr.right2 >= 0.0)
        curv = left - 2 * p + right
        with np.errstate(divide="ignore", invalid="ignore"):
            off = np.where(ok & (curv < 0), 0.5 * (left - right) / curv, 0.0)
        off = np.clip(off, -0.5, 0.5)
        peak = np.where(tr.state > 0, p - 0.25 * (left - right) * off, np.nan)
        t = np.where(tr.state > 0, tr.tpeak + off * self.dt, np.nan)
        return peak, t

    def probe_history(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (s), particle forces (N), shape (samples, probes)) recorded so far."""
        r = self.records
        k = int(r.probe_count[0])
        return np.arange(1, k + 1) * r.probe_stride * self.dt, r.probe_out[:k, : len(r.probes)]

    def energy_history(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (s), total energies (J)) recorded so far, the initial energy first."""
        r = self.records
        k = int(r.energy_count[0])
        return (np.concatenate([[0.0], np.arange(1, k + 1) * r.energy_stride * self.dt]),
                np.concatenate([[self._e0], r.energy_out[:k]]))


def _widen(a):
    """(n, 2) arrays of a 2d run back to (n, 3), z = 0."""
    return a.copy() if a.shape[1] == 3 else np.column_stack([a, np.zeros(len(a))])
