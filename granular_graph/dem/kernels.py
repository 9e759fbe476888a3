r"""Numba kernels on flat arrays: the contact law, the seed's particle force, integrators.

Contract
--------
Pure functions of numpy arrays and named tuples of them (no networkx, no sympy,
no Python objects), float64, serial, no fastmath.  The state is the beads'
**displacements** u from their reference positions (the seed's u_i) and
velocities: overlaps of micrometres are then computed from numbers of their own
size, not as differences of positions of metres, which keeps them exact to
~1e-16 relative whatever the network's extent.

The arrays travel in five named bundles (namedtuples, which numba passes as
typed structs: no per-call cost), built by
:class:`~granular_graph.dem.stepper.Stepper` from a
:class:`~granular_graph.dem.geometry.DemModel`:

* :class:`Beads` ``(disp, vel, inv_mass, mass, force, absf, awake)``: the state,
  the net force on every bead and the sums of its |force components|, and
  ``awake`` (below);
* :class:`Contacts` ``(i, j, k, r, sep, c0)``: bead pair, stiffness K,
  r = R_i + R_j, the reference separation s = x0_j - x0_i and c0 = r^2 - |s|^2
  (0 for pairs that touch).  The overlap is ``delta = r - |s + u_j - u_i|``,
  evaluated as ``(c0 - q) / (r + d)`` with ``q = e . (2 s + e)``,
  ``e = u_j - u_i``, which never subtracts two metre-sized numbers;
* :class:`Walls` ``(bead, normal, k, overlap)``: single walls (corner backings,
  sensors): unit normal into the bead, stiffness, reference overlap;
  ``delta = overlap - n . u``;
* :class:`Channels` ``(lateral, k)``: every bead's channel, its lateral unit
  vector l and stiffness: in 3d two walls with normals ``(+-l + z) / sqrt 2``,
  in 2d ``+-l``, both touching at rest and evaluated from one projection
  ``l . u``;
* :class:`Trackers` and :class:`Records`: the leading-pulse trackers and the
  probe / energy outputs of :func:`run`.

The contact law
    Every contact, wall and channel force and every stored energy comes from
    one ``@njit(inline="always")`` triple, :func:`contact_force`,
    :func:`contact_energy` and :func:`contact_dissipation`, the kernel form of
    :data:`granular_graph.contact.HERTZ` (``tests/test_contact.py`` pins them
    to it).  The force receives the overlap rate; with ``DISSIPATIVE`` set the
    kernels integrate the dissipated power into ``Records.dissipated`` and the
    recorded energy includes it (see :mod:`granular_graph.contact` for adding
    a law).  Compression only: no force where ``delta <= 0``.

The seed's particle force of bead i is
:math:`F_i = \sqrt{\sum_a (\tfrac12\sum_j |F_{ij}\cdot\hat a|)^2}` over the axes
a = x, y, z and every contact j of the bead, walls included.

:func:`run` advances ``n_steps`` steps with velocity Verlet (``method=0``) or
classical RK4 (``method=1``) and updates, per bead, the leading-pulse tracker:
a bead's leading pulse starts when F_i first exceeds its threshold, its peak is
the largest F_i until F_i falls below half that peak, refined by a parabola
through the three samples around the peak.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ..contact import HERTZ

__all__ = ["Beads", "Contacts", "Walls", "Channels", "Trackers", "Records", "contact_force", "contact_energy",
           "contact_dissipation", "DISSIPATIVE", "forces", "energy", "particle_force", "run", "VERLET", "RK4"]

VERLET = 0
RK4 = 1

Beads = namedtuple("Beads", "disp vel inv_mass mass force absf awake")
Beads.__doc__ = """Bead state: displacements and velocities (n, dim), 1/m and m (n,), net force and
|component| sums (n, dim), awake flags (n,) uint8."""
Contacts = namedtuple("Contacts", "i j k r sep c0")
Contacts.__doc__ = "Bead-bead contacts: pair (int64), stiffness, R_i + R_j, reference separation (m, dim), c0."
Walls = namedtuple("Walls", "bead normal k overlap")
Walls.__doc__ = "Single walls: bead (int64), unit normal into it (w, dim), stiffness, reference overlap."
Channels = namedtuple("Channels", "lateral k")
Channels.__doc__ = "Every bead's channel: in-plane lateral unit vector (n, 2) and bead-wall stiffness (n,)."
Trackers = namedtuple("Trackers", "thr2 state peak2 tpeak left2 right2 prev2 f2")
Trackers.__doc__ = """Leading-pulse trackers, per bead: squared threshold, state (int8), squared peak and its
time, squared samples before / after the peak and the previous one, current squared F_i."""
Records = namedtuple("Records", "probes probe_stride probe_out probe_count energy_stride energy_out energy_count "
                                "dissipated")
Records.__doc__ = """Outputs of run(): probe beads (int64), stride (steps; 0 = none), output rows and their
counter (int64[1]); the same for the total energy; the work dissipated so far (float[1], J)."""

# Leading-pulse tracker states.
_WAITING, _RISING, _DONE = 0, 1, 2

# ---------------------------------------------------------------------------------------------
# The contact law, kernel side: HERTZ.force / energy / dissipation (granular_graph.contact).

DISSIPATIVE = False
"""Whether contact_dissipation can be non-zero; a compile-time constant (False: its accounting compiles away)."""

_ENERGY_FACTOR = 1.0 / (HERTZ.exponent + 1.0)  # K delta^(n+1) / (n+1): 2/5 for Hertz


@njit(inline="always")
def contact_force(k, delta, rate):
    """Normal force of a contact of stiffness ``k`` at overlap ``delta > 0`` closing at ``rate``.

    Hertz: ``k delta**HERTZ.exponent``, written ``delta * sqrt(delta)`` (a square root is several
    times cheaper than a power); the elastic law ignores ``rate`` = d(delta)/dt, whose evaluation
    then compiles away.
    """
    return k * delta * np.sqrt(delta)


@njit(inline="always")
def contact_energy(k, delta):
    """Recoverable energy of the contact at overlap ``delta > 0``: ``k delta^(n+1) / (n+1)``."""
    return _ENERGY_FACTOR * k * delta * delta * np.sqrt(delta)


@njit(inline="always")
def contact_dissipation(k, delta, rate):
    """Power absorbed by the non-conservative part of contact_force (W): 0 for Hertz."""
    return 0.0


# ---------------------------------------------------------------------------------------------
# Forces.


@njit(cache=True, error_model="numpy")
def _contacts3(u, vel, contacts, force, absf, awake):
    ci, cj, ck, cr, cs, c0 = contacts
    p = 0.0
    for c in range(ci.shape[0]):
        i = ci[c]
        j = cj[c]
        if awake[i] == 0 and awake[j] == 0:
            continue  # neither bead has ever moved: the pair still just touches
        ex = u[j, 0] - u[i, 0]
        ey = u[j, 1] - u[i, 1]
        ez = u[j, 2] - u[i, 2]
        sx = cs[c, 0]
        sy = cs[c, 1]
        sz = cs[c, 2]
        # d^2 - |s|^2 from the displacements alone: no cancellation of metre-sized terms
        q = ex * (2.0 * sx + ex) + ey * (2.0 * sy + ey) + ez * (2.0 * sz + ez)
        if q < c0[c]:
            r = cr[c]
            d = np.sqrt(r * r - c0[c] + q)
            delta = (c0[c] - q) / (r + d)  # = r - d, exactly as small as it is
            rate = -((sx + ex) * (vel[j, 0] - vel[i, 0]) + (sy + ey) * (vel[j, 1] - vel[i, 1])
                     + (sz + ez) * (vel[j, 2] - vel[i, 2])) / d
            s = contact_force(ck[c], delta, rate) / d
            if DISSIPATIVE:
                p += contact_dissipation(ck[c], delta, rate)
            fx = s * (sx + ex)
            fy = s * (sy + ey)
            fz = s * (sz + ez)
            force[i, 0] -= fx
            force[i, 1] -= fy
            force[i, 2] -= fz
            force[j, 0] += fx
            force[j, 1] += fy
            force[j, 2] += fz
            ax = abs(fx)
            ay = abs(fy)
            az = abs(fz)
            absf[i, 0] += ax
            absf[i, 1] += ay
            absf[i, 2] += az
            absf[j, 0] += ax
            absf[j, 1] += ay
            absf[j, 2] += az
            awake[i] = 1
            awake[j] = 1
    return p


@njit(cache=True, error_model="numpy")
def _contacts2(u, vel, contacts, force, absf, awake):
    # The same law for beads confined to the plane (u has two columns).
    ci, cj, ck, cr, cs, c0 = contacts
    p = 0.0
    for c in range(ci.shape[0]):
        i = ci[c]
        j = cj[c]
        if awake[i] == 0 and awake[j] == 0:
            continue
        ex = u[j, 0] - u[i, 0]
        ey = u[j, 1] - u[i, 1]
        sx = cs[c, 0]
        sy = cs[c, 1]
        q = ex * (2.0 * sx + ex) + ey * (2.0 * sy + ey)
        if q < c0[c]:
            r = cr[c]
            d = np.sqrt(r * r - c0[c] + q)
            delta = (c0[c] - q) / (r + d)
            rate = -((sx + ex) * (vel[j, 0] - vel[i, 0]) + (sy + ey) * (vel[j, 1] - vel[i, 1])) / d
            s = contact_force(ck[c], delta, rate) / d
            if DISSIPATIVE:
                p += contact_dissipation(ck[c], delta, rate)
            fx = s * (sx + ex)
            fy = s * (sy + ey)
            force[i, 0] -= fx
            force[i, 1] -= fy
            force[j, 0] += fx
            force[j, 1] += fy
            ax = abs(fx)
            ay = abs(fy)
            absf[i, 0] += ax
            absf[i, 1] += ay
            absf[j, 0] += ax
            absf[j, 1] += ay
            awake[i] = 1
            awake[j] = 1
    return p


@njit(cache=True, error_model="numpy")
def _walls3(u, vel, walls, force, absf, awake):
    wb, wn, wk, w0 = walls
    p = 0.0
    for w in range(wb.shape[0]):
        b = wb[w]
        if awake[b] == 0:
            continue
        nx = wn[w, 0]
        ny = wn[w, 1]
        nz = wn[w, 2]
        delta = w0[w] - (u[b, 0] * nx + u[b, 1] * ny + u[b, 2] * nz)
        if delta > 0.0:
            rate = -(vel[b, 0] * nx + vel[b, 1] * ny + vel[b, 2] * nz)
            f = contact_force(wk[w], delta, rate)
            if DISSIPATIVE:
                p += contact_dissipation(wk[w], delta, rate)
            force[b, 0] += f * nx
            force[b, 1] += f * ny
            force[b, 2] += f * nz
            absf[b, 0] += abs(f * nx)
            absf[b, 1] += abs(f * ny)
            absf[b, 2] += abs(f * nz)
    return p


@njit(cache=True, error_model="numpy")
def _walls2(u, vel, walls, force, absf, awake):
    wb, wn, wk, w0 = walls
    p = 0.0
    for w in range(wb.shape[0]):
        b = wb[w]
        if awake[b] == 0:
            continue
        nx = wn[w, 0]
        ny = wn[w, 1]
        delta = w0[w] - (u[b, 0] * nx + u[b, 1] * ny)
        if delta > 0.0:
            rate = -(vel[b, 0] * nx + vel[b, 1] * ny)
            f = contact_force(wk[w], delta, rate)
            if DISSIPATIVE:
                p += contact_dissipation(wk[w], delta, rate)
            force[b, 0] += f * nx
            force[b, 1] += f * ny
            absf[b, 0] += abs(f * nx)
            absf[b, 1] += abs(f * ny)
    return p


_S2 = 1.0 / np.sqrt(2.0)


@njit(cache=True, error_model="numpy")
def _channels3(u, vel, channels, force, absf, awake):
    # The v-channel of bead i: walls with normals (l + z)/sqrt2 and (-l + z)/sqrt2.
    cl, cwk = channels
    p = 0.0
    for i in range(u.shape[0]):
        if awake[i] == 0:
            continue
        lx = cl[i, 0]
        ly = cl[i, 1]
        a = u[i, 0] * lx + u[i, 1] * ly
        b = u[i, 2]
        for sign in (1.0, -1.0):
            delta = -(sign * a + b) * _S2
            if delta > 0.0:
                rate = -(sign * (vel[i, 0] * lx + vel[i, 1] * ly) + vel[i, 2]) * _S2
                f = contact_force(cwk[i], delta, rate) * _S2
                if DISSIPATIVE:
                    p += contact_dissipation(cwk[i], delta, rate)
                fx = sign * f * lx
                fy = sign * f * ly
                force[i, 0] += fx
                force[i, 1] += fy
                force[i, 2] += f
                absf[i, 0] += abs(fx)
                absf[i, 1] += abs(fy)
                absf[i, 2] += f
    return p


@njit(cache=True, error_model="numpy")
def _channels2(u, vel, channels, force, absf, awake):
    # Lateral walls with normals +l and -l: at most one is pressed.
    cl, cwk = channels
    p = 0.0
    for i in range(u.shape[0]):
        if awake[i] == 0:
            continue
        lx = cl[i, 0]
        ly = cl[i, 1]
        s = u[i, 0] * lx + u[i, 1] * ly
        if s != 0.0:
            delta = abs(s)
            vs = vel[i, 0] * lx + vel[i, 1] * ly
            rate = vs if s > 0.0 else -vs
            fm = contact_force(cwk[i], delta, rate)
            if DISSIPATIVE:
                p += contact_dissipation(cwk[i], delta, rate)
            f = -fm if s > 0.0 else fm
            fx = f * lx
            fy = f * ly
            force[i, 0] += fx
            force[i, 1] += fy
            absf[i, 0] += abs(fx)
            absf[i, 1] += abs(fy)
    return p


@njit(cache=True, error_model="numpy")
def _add_forces(u, vel, contacts, walls, channels, force, absf, awake):
    """Add every force at (u, vel) to force / absf; returns the dissipated power (W)."""
    if u.shape[1] == 3:
        p = _contacts3(u, vel, contacts, force, absf, awake)
        p += _channels3(u, vel, channels, force, absf, awake)
        p += _walls3(u, vel, walls, force, absf, awake)
    else:
        p = _contacts2(u, vel, contacts, force, absf, awake)
        p += _channels2(u, vel, channels, force, absf, awake)
        p += _walls2(u, vel, walls, force, absf, awake)
    return p


@njit(cache=True, error_model="numpy")
def forces(u, vel, contacts, walls, channels, force, absf):
    """Net force on every bead (``force``) and the sums of |force components| (``absf``).

    ``u`` (displacements) and ``vel`` have 3 columns (3d mode) or 2 (2d mode); so do
    ``contacts.sep`` and ``walls.normal``.  Returns the power dissipated (W; 0 for Hertz).
    """
    force[:, :] = 0.0
    absf[:, :] = 0.0
    return _add_forces(u, vel, contacts, walls, channels, force, absf, np.ones(u.shape[0], np.uint8))


@njit(cache=True, error_model="numpy")
def particle_force(absf, out):
    """The seed's F_i of every bead from the |component| sums."""
    for i in range(absf.shape[0]):
        q = 0.0
        for a in range(absf.shape[1]):
            q += absf[i, a] ** 2
        out[i] = 0.5 * np.sqrt(q)


@njit(cache=True, error_model="numpy")
def energy(u, vel, mass, contacts, walls, channels):
    """Kinetic energy plus the stored energies (contact_energy) of contacts, walls and channels (J)."""
    ci, cj, ck, cr, cs, c0 = contacts
    wb, wn, wk, w0 = walls
    cl, cwk = channels
    dim = u.shape[1]
    e = 0.0
    for i in range(u.shape[0]):
        v2 = 0.0
        for a in range(dim):
            v2 += vel[i, a] ** 2
        e += 0.5 * mass[i] * v2
    for c in range(ci.shape[0]):
        i = ci[c]
        j = cj[c]
        q = 0.0
        for a in range(dim):
            e_a = u[j, a] - u[i, a]
            q += e_a * (2.0 * cs[c, a] + e_a)
        if q < c0[c]:
            delta = (c0[c] - q) / (cr[c] + np.sqrt(cr[c] * cr[c] - c0[c] + q))
            e += contact_energy(ck[c], delta)
    for w in range(wb.shape[0]):
        b = wb[w]
        delta = w0[w]
        for a in range(dim):
            delta -= u[b, a] * wn[w, a]
        if delta > 0.0:
            e += contact_energy(wk[w], delta)
    for i in range(u.shape[0]):  # the channels' two walls
        s = u[i, 0] * cl[i, 0] + u[i, 1] * cl[i, 1]
        if dim == 3:
            for sign in (1.0, -1.0):
                delta = -(sign * s + u[i, 2]) * _S2
                if delta > 0.0:
                    e += contact_energy(cwk[i], delta)
        else:
            delta = abs(s)
            e += contact_energy(cwk[i], delta)
    return e


_RK4_WEIGHTS = 6.0  # the sum of classical RK4's stage weights 1, 2, 2, 1


@njit(cache=True, error_model="numpy")
def run(method, n_steps, dt, t0, step0, beads, contacts, walls, channels, trackers, records):
    """Advance ``n_steps`` steps from time ``t0`` (global step ``step0``); returns the new time.

    ``beads.force`` / ``beads.absf`` must hold the forces at the state on entry (they do on
    exit); ``trackers.f2`` receives the squared particle forces of the beads whose leading
    pulse is still being tracked.  Probe particle forces are written every
    ``records.probe_stride`` steps and the total energy (kinetic + stored + dissipated so
    far) every ``records.energy_stride`` steps (global step counter ``step0`` + k), into
    the preallocated outputs at the rows given by ``probe_count[0]`` / ``energy_count[0]``,
    which are advanced.

    ``beads.awake[i]`` is 0 for a bead that has never moved nor felt a force: such a bead
    stays exactly where it is, so velocity Verlet skips its contacts (unless the other end
    is awake), walls and tracker; a contact that closes wakes both its beads.  RK4 treats
    every bead as awake.
    """
    pos, vel, inv_mass, mass, force, absf, awake = beads
    thr2, state, peak2, tpeak, left2, right2, prev2, f2 = trackers
    probes, probe_stride, probe_out, probe_count, energy_stride, energy_out, energy_count, dissipated = records
    n = pos.shape[0]
    dim = pos.shape[1]
    t = t0
    h = 0.5 * dt
    nd = n * dim
    pf = pos.reshape(nd)
    vf = vel.reshape(nd)
    ff = force.reshape(nd)
    af = absf.reshape(nd)
    hm = np.empty(nd)  # half-kick factor per component
    for i in range(n):
        for a in range(dim):
            hm[i * dim + a] = h * inv_mass[i]
    if method == 1:
        awake[:] = 1
    x0 = np.empty_like(pos) if method == 1 else pos
    v0 = np.empty_like(vel) if method == 1 else vel
    kx = np.empty_like(pos) if method == 1 else pos
    kv = np.empty_like(vel) if method == 1 else vel
    for step in range(n_steps):
        t = t0 + (step + 1) * dt
        if method == 0:
            # Velocity Verlet, fused: kick + drift + clear the accumulators in one flat,
            # vectorisable pass over the n * dim components (a no-op for sleeping beads) ...
            for k in range(nd):
                vf[k] += hm[k] * ff[k]
                pf[k] += dt * vf[k]
                ff[k] = 0.0
                af[k] = 0.0
            # (a rate-dependent law sees the half-step velocity here: first order in its damping)
            pw = _add_forces(pos, vel, contacts, walls, channels, force, absf, awake)
            if DISSIPATIVE:
                dissipated[0] += pw * dt
            # ... then the second kick.
            for k in range(nd):
                vf[k] += hm[k] * ff[k]
        else:
            # Classical RK4 on (x, v): four force evaluations, weights 1, 2, 2, 1.
            for i in range(n):
                for a in range(dim):
                    x0[i, a] = pos[i, a]
                    v0[i, a] = vel[i, a]
                    kx[i, a] = vel[i, a]
                    kv[i, a] = force[i, a] * inv_mass[i]
            pw = 0.0
            if DISSIPATIVE:
                pw = forces(pos, vel, contacts, walls, channels, force, absf)
            for stage in range(3):
                c = h if stage < 2 else dt
                for i in range(n):
                    for a in range(dim):
                        pos[i, a] = x0[i, a] + c * vel[i, a]
                        vel[i, a] = v0[i, a] + c * force[i, a] * inv_mass[i]
                wgt = 2.0 if stage < 2 else 1.0
                pw += wgt * forces(pos, vel, contacts, walls, channels, force, absf)
                for i in range(n):
                    for a in range(dim):
                        kx[i, a] += wgt * vel[i, a]
                        kv[i, a] += wgt * force[i, a] * inv_mass[i]
            for i in range(n):
                for a in range(dim):
                    pos[i, a] = x0[i, a] + dt / _RK4_WEIGHTS * kx[i, a]
                    vel[i, a] = v0[i, a] + dt / _RK4_WEIGHTS * kv[i, a]
            forces(pos, vel, contacts, walls, channels, force, absf)
            if DISSIPATIVE:
                dissipated[0] += dt / _RK4_WEIGHTS * pw
        # Leading-pulse trackers, written out here: a helper taking the arrays would pay
        # reference counting on every bead and step.  Beads still asleep feel nothing.
        for i in range(n):
            s = state[i]
            if awake[i] == 0 or s == _DONE:
                continue  # asleep, or its leading pulse is recorded
            x = 0.0
            for a in range(dim):
                x += absf[i, a] * absf[i, a]
            x *= 0.25
            f2[i] = x
            if s == _WAITING:
                if x > thr2[i]:
                    state[i] = _RISING
                    peak2[i] = x
                    tpeak[i] = t
                    left2[i] = prev2[i]
                    right2[i] = -1.0
            elif s == _RISING:
                if x > peak2[i]:
                    left2[i] = prev2[i]
                    peak2[i] = x
                    tpeak[i] = t
                    right2[i] = -1.0
                else:
                    if right2[i] < 0.0:
                        right2[i] = x
                    if x < 0.25 * peak2[i]:  # below half the peak force: the pulse has passed
                        state[i] = _DONE
            prev2[i] = x
        g = step0 + step + 1
        if probe_stride > 0 and g % probe_stride == 0 and probe_count[0] < probe_out.shape[0]:
            k = probe_count[0]
            for p in range(probes.shape[0]):
                q = 0.0
                for a in range(dim):
                    q += absf[probes[p], a] * absf[probes[p], a]
                probe_out[k, p] = 0.5 * np.sqrt(q)
            probe_count[0] = k + 1
        if energy_stride > 0 and g % energy_stride == 0 and energy_count[0] < energy_out.shape[0]:
            energy_out[energy_count[0]] = energy(pos, vel, mass, contacts, walls, channels) + dissipated[0]
            energy_count[0] += 1
    return t
