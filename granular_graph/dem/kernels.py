r"""Numba kernels on flat arrays: Hertz forces, the seed's particle force, integrators.

Contract
--------
Pure functions of numpy arrays (no networkx, no sympy, no Python objects),
float64, serial, no fastmath.  The state is the beads' **displacements** u from
their reference positions (the seed's u_i) and velocities: overlaps of micro-
metres are then computed from numbers of their own size, not as differences of
positions of metres, which keeps them exact to ~1e-16 relative whatever the
network's extent.  Arrays are those of
:class:`~granular_graph.dem.geometry.DemModel`:

* contacts ``(ci, cj, ck, cr, cs, c0)``: bead pair, stiffness K, r = R_i + R_j,
  the reference separation s = x0_j - x0_i and c0 = r^2 - |s|^2 (0 for pairs that
  touch); the force ``K delta^(3/2)`` with ``delta = r - |s + u_j - u_i|`` acts
  only in compression (no tension).  delta is evaluated as
  ``(c0 - q) / (r + d)`` with ``q = e . (2 s + e)``, ``e = u_j - u_i``, which
  never subtracts two metre-sized numbers;
* walls ``(wb, wn, wk, w0, cl, cwk)``: single walls (bead, unit normal into the
  bead, stiffness, reference overlap; ``delta = w0 - n . u``), then every bead's
  channel (its lateral unit vector l and stiffness): in 3d two walls with normals
  ``(+-l + z) / sqrt 2``, in 2d ``+-l``, both touching at rest and evaluated from
  one projection ``l . u``.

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

import numpy as np
from numba import njit

__all__ = ["forces", "energy", "particle_force", "run", "VERLET", "RK4"]

VERLET = 0
RK4 = 1

# Leading-pulse tracker states.
_WAITING, _RISING, _DONE = 0, 1, 2


@njit(cache=True, error_model="numpy")
def _contacts3(u, ci, cj, ck, cr, cs, c0, force, absf, awake):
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
            s = ck[c] * delta * np.sqrt(delta) / d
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


@njit(cache=True, error_model="numpy")
def _contacts2(u, ci, cj, ck, cr, cs, c0, force, absf, awake):
    # The same Hertz law for beads confined to the plane (u has two columns).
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
            s = ck[c] * delta * np.sqrt(delta) / d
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


@njit(cache=True, error_model="numpy")
def _walls3(u, wb, wn, wk, w0, force, absf, awake):
    for w in range(wb.shape[0]):
        b = wb[w]
        if awake[b] == 0:
            continue
        nx = wn[w, 0]
        ny = wn[w, 1]
        nz = wn[w, 2]
        delta = w0[w] - (u[b, 0] * nx + u[b, 1] * ny + u[b, 2] * nz)
        if delta > 0.0:
            f = wk[w] * delta * np.sqrt(delta)
            force[b, 0] += f * nx
            force[b, 1] += f * ny
            force[b, 2] += f * nz
            absf[b, 0] += abs(f * nx)
            absf[b, 1] += abs(f * ny)
            absf[b, 2] += abs(f * nz)


@njit(cache=True, error_model="numpy")
def _walls2(u, wb, wn, wk, w0, force, absf, awake):
    for w in range(wb.shape[0]):
        b = wb[w]
        if awake[b] == 0:
            continue
        nx = wn[w, 0]
        ny = wn[w, 1]
        delta = w0[w] - (u[b, 0] * nx + u[b, 1] * ny)
        if delta > 0.0:
            f = wk[w] * delta * np.sqrt(delta)
            force[b, 0] += f * nx
            force[b, 1] += f * ny
            absf[b, 0] += abs(f * nx)
            absf[b, 1] += abs(f * ny)


_S2 = 1.0 / np.sqrt(2.0)


@njit(cache=True, error_model="numpy")
def _channels3(u, cl, cwk, force, absf, awake):
    # The v-channel of bead i: walls with normals (l + z)/sqrt2 and (-l + z)/sqrt2.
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
                f = cwk[i] * delta * np.sqrt(delta) * _S2
                fx = sign * f * lx
                fy = sign * f * ly
                force[i, 0] += fx
                force[i, 1] += fy
                force[i, 2] += f
                absf[i, 0] += abs(fx)
                absf[i, 1] += abs(fy)
                absf[i, 2] += f


@njit(cache=True, error_model="numpy")
def _channels2(u, cl, cwk, force, absf, awake):
    # Lateral walls with normals +l and -l: at most one is pressed.
    for i in range(u.shape[0]):
        if awake[i] == 0:
            continue
        lx = cl[i, 0]
        ly = cl[i, 1]
        s = u[i, 0] * lx + u[i, 1] * ly
        if s != 0.0:
            delta = abs(s)
            f = -cwk[i] * delta * np.sqrt(delta) if s > 0.0 else cwk[i] * delta * np.sqrt(delta)
            fx = f * lx
            fy = f * ly
            force[i, 0] += fx
            force[i, 1] += fy
            absf[i, 0] += abs(fx)
            absf[i, 1] += abs(fy)


@njit(cache=True, error_model="numpy")
def forces(u, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk, force, absf):
    """Net force on every bead (``force``) and the sums of |force components| (``absf``).

    ``u`` (displacements) has 3 columns (3d mode) or 2 (2d mode); so do ``cs`` and ``wn``.
    """
    force[:, :] = 0.0
    absf[:, :] = 0.0
    _add_forces(u, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk, force, absf, np.ones(u.shape[0], np.uint8))


@njit(cache=True, error_model="numpy")
def _add_forces(u, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk, force, absf, awake):
    if u.shape[1] == 3:
        _contacts3(u, ci, cj, ck, cr, cs, c0, force, absf, awake)
        _channels3(u, cl, cwk, force, absf, awake)
        _walls3(u, wb, wn, wk, w0, force, absf, awake)
    else:
        _contacts2(u, ci, cj, ck, cr, cs, c0, force, absf, awake)
        _channels2(u, cl, cwk, force, absf, awake)
        _walls2(u, wb, wn, wk, w0, force, absf, awake)


@njit(cache=True, error_model="numpy")
def particle_force(absf, out):
    """The seed's F_i of every bead from the |component| sums."""
    for i in range(absf.shape[0]):
        q = 0.0
        for a in range(absf.shape[1]):
            q += absf[i, a] ** 2
        out[i] = 0.5 * np.sqrt(q)


@njit(cache=True, error_model="numpy")
def energy(u, vel, mass, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk):
    """Kinetic energy plus the Hertz potentials (2/5) K delta^(5/2) of contacts and walls."""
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
            e += 0.4 * ck[c] * delta * delta * np.sqrt(delta)
    for w in range(wb.shape[0]):
        b = wb[w]
        delta = w0[w]
        for a in range(dim):
            delta -= u[b, a] * wn[w, a]
        if delta > 0.0:
            e += 0.4 * wk[w] * delta * delta * np.sqrt(delta)
    for i in range(u.shape[0]):  # the channels' two walls
        s = u[i, 0] * cl[i, 0] + u[i, 1] * cl[i, 1]
        if dim == 3:
            for sign in (1.0, -1.0):
                delta = -(sign * s + u[i, 2]) * _S2
                if delta > 0.0:
                    e += 0.4 * cwk[i] * delta * delta * np.sqrt(delta)
        else:
            delta = abs(s)
            e += 0.4 * cwk[i] * delta * delta * np.sqrt(delta)
    return e


@njit(cache=True, error_model="numpy")
def run(method, n_steps, dt, t0, pos, vel, inv_mass, mass, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk,
        force, absf, f2, thr2, state, peak2, tpeak, left2, right2, prev2,
        probes, probe_stride, probe_out, probe_count, energy_stride, energy_out, energy_count, step0,
        awake):
    """Advance ``n_steps`` steps from time ``t0``; returns the new time.

    ``force``/``absf`` must hold the forces at ``pos`` on entry (they do on
    exit); ``f2`` receives the squared particle forces of the beads whose
    leading pulse is still being tracked.  Probe particle forces
    are written every ``probe_stride`` steps and the total energy every
    ``energy_stride`` steps (global step counter ``step0`` + k), into
    preallocated outputs at the rows given by ``probe_count[0]`` /
    ``energy_count[0]``, which are advanced.

    ``awake[i]`` is 0 for a bead that has never moved nor felt a force: such a
    bead stays exactly where it is, so velocity Verlet skips its contacts
    (unless the other end is awake), walls and tracker; a contact that closes
    wakes both its beads.  RK4 treats every bead as awake.
    """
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
            _add_forces(pos, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk, force, absf, awake)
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
            for stage in range(3):
                c = h if stage < 2 else dt
                for i in range(n):
                    for a in range(dim):
                        pos[i, a] = x0[i, a] + c * vel[i, a]
                        vel[i, a] = v0[i, a] + c * force[i, a] * inv_mass[i]
                forces(pos, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk, force, absf)
                wgt = 2.0 if stage < 2 else 1.0
                for i in range(n):
                    for a in range(dim):
                        kx[i, a] += wgt * vel[i, a]
                        kv[i, a] += wgt * force[i, a] * inv_mass[i]
            for i in range(n):
                for a in range(dim):
                    pos[i, a] = x0[i, a] + dt / 6.0 * kx[i, a]
                    vel[i, a] = v0[i, a] + dt / 6.0 * kv[i, a]
            forces(pos, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk, force, absf)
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
            energy_out[energy_count[0]] = energy(pos, vel, mass, ci, cj, ck, cr, cs, c0, wb, wn, wk, w0, cl, cwk)
            energy_count[0] += 1
    return t
