r"""Numba kernels on flat arrays: the contact law, the seed's particle force, integrators.

Contract
--------
Pure functions of numpy arrays and named tuples of them (no networkx, no sympy,
no Python objects), float64, no fastmath (but for the reassociated sum of the damping
work); velocity Verlet of a large scene runs on numba's threads (``_verlet``) with the
result of the serial run, bit for bit.  The state is the beads'
**displacements** u from their reference positions (the seed's u_i) and
velocities: overlaps of micrometres are then computed from numbers of their own
size, not as differences of positions of metres, which keeps them exact to
~1e-16 relative whatever the network's extent.

The arrays travel in named bundles (namedtuples, which numba passes as
typed structs), built by
:class:`~granular_graph.dem.stepper.Stepper` from a
:class:`~granular_graph.dem.geometry.DemModel`:

* :class:`Law` ``(linear, damping, limit)``: the contact law as integer flags
  (:func:`law_bundle` of a :class:`~granular_graph.contact.ContactLaw`);
* :class:`Beads` ``(disp, vel, inv_mass, mass, force, absf, awake, dforce)``: the
  state, the net force on every bead and the sums of its |force components|,
  ``awake`` (below) and the damping part of the net force;
* :class:`Contacts` ``(i, j, k, r, sep, c0, g)``: bead pair, stiffness K,
  r = R_i + R_j, the reference separation s = x0_j - x0_i and c0 = r^2 - |s|^2
  (0 for pairs that touch).  The overlap is ``delta = r - |s + u_j - u_i|``,
  evaluated as ``(c0 - q) / (r + d)`` with ``q = e . (2 s + e)``,
  ``e = u_j - u_i``, which never subtracts two metre-sized numbers; ``g`` is the
  per-contact damping constant (:func:`contact_force`);
* :class:`Walls` ``(bead, normal, k, overlap, g)``: single walls (corner backings,
  sensors): unit normal into the bead, stiffness, reference overlap;
  ``delta = overlap - n . u``;
* :class:`Channels` ``(lateral, k, g)``: every bead's channel, its lateral unit
  vector l and stiffness: in 3d two walls with normals ``(+-l + z) / sqrt 2``,
  in 2d ``+-l``, both touching at rest and evaluated from one projection
  ``l . u``;
* :class:`Trackers` and :class:`Records`: the leading-pulse trackers and the
  probe / energy outputs of :func:`run`;
* :class:`Blocks`: the blocks of BLOCK beads and contacts velocity Verlet runs over
  (those the pulse has reached), the contacts' colours, the bead-to-contact map.

The contact law
    Every contact, wall and channel force and every stored energy comes from
    one ``@njit(inline="always")`` pair, :func:`contact_force` and
    :func:`contact_energy`, the kernel form of
    :class:`granular_graph.contact.ContactLaw` (Hertz or Hooke, elastic or with
    LAMMPS's viscoelastic / tsuji damping; ``tests/test_contact.py`` and
    ``tests/test_dissipation.py`` pin them to it).  The force receives the
    overlap rate; an elastic law runs the elastic kernels' arithmetic exactly
    (bit for bit: tests/data/elastic_golden.npz), a damped one books the work
    of its damping forces in ``Records.dissipated`` and the recorded energy
    includes it.  No force where ``delta <= 0``; a damped contact may pull
    while it opens, as in LAMMPS (``Law.limit``: LAMMPS's limit_damping).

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
from numba import njit, prange

from ..contact import HERTZ

__all__ = ["wall_forces", "Law", "Beads", "Contacts", "Walls", "Channels", "Trackers", "Records", "contact_force",
           "contact_energy", "law_bundle", "forces", "energy", "particle_force", "run", "freeze", "VERLET", "RK4",
           "ELASTIC", "VISCOELASTIC", "TSUJI", "MASS_VELOCITY"]

VERLET = 0
RK4 = 1

# Law.damping codes
ELASTIC, VISCOELASTIC, TSUJI, MASS_VELOCITY = 0, 1, 2, 3
_DAMPING_CODES = {None: ELASTIC, "viscoelastic": VISCOELASTIC, "tsuji": TSUJI, "mass_velocity": MASS_VELOCITY}

Law = namedtuple("Law", "linear damping limit")
Law.__doc__ = """The contact law as kernel flags (int64): linear (1: Hooke F = k delta, 0: Hertz
F = K delta^(3/2)), damping (ELASTIC, VISCOELASTIC or TSUJI), limit (1: LAMMPS's limit_damping)."""
Beads = namedtuple("Beads", "disp vel inv_mass mass force absf awake dforce")
Beads.__doc__ = """Bead state: displacements and velocities (n, dim), 1/m and m (n,), net force and
|component| sums (n, dim), awake flags (n,) uint8, and the damping part of the net force (n, dim)."""
Contacts = namedtuple("Contacts", "i j k r sep c0 g")
Contacts.__doc__ = ("Bead-bead contacts: pair (int64), stiffness, R_i + R_j, reference separation (m, dim), c0, "
                    "damping constant g (contact_force).")
Walls = namedtuple("Walls", "bead normal k overlap g")
Walls.__doc__ = "Single walls: bead (int64), unit normal into it (w, dim), stiffness, reference overlap, damping g."
Channels = namedtuple("Channels", "lateral k g")
Channels.__doc__ = ("Every bead's channel: in-plane lateral unit vector (n, 2), bead-wall stiffness (n,), "
                    "damping g (n,).")
Trackers = namedtuple("Trackers", "thr2 state peak2 tpeak left2 right2 prev2")
Trackers.__doc__ = """Leading-pulse trackers, per bead: squared threshold, state (int8), squared peak and its
time, squared samples before / after the peak, and the latest one (F_i^2 of a bead still tracked)."""
Records = namedtuple("Records", "probes probe_stride probe_out probe_count energy_stride energy_out energy_count "
                                "dissipated")
Records.__doc__ = """Outputs of run(): probe beads (int64), stride (steps; 0 = none), output rows and their
counter (int64[1]); the same for the total energy; the work dissipated so far (float[1], J)."""

# Leading-pulse tracker states.
_WAITING, _RISING, _DONE = 0, 1, 2
DONE = _DONE  # a tracker whose leading pulse is recorded (Stepper.recorded)


def law_bundle(law) -> Law:
    """The kernel flags of a :class:`~granular_graph.contact.ContactLaw`."""
    damping = law.damping
    if law.name != "hooke" and damping is None:
        return None  # elastic Hertz: the kernels compile the elastic arithmetic alone (their branches on None)
    return Law(np.int64(1 if law.name == "hooke" else 0),
               np.int64(_DAMPING_CODES[None if damping is None else damping.model]),
               np.int64(1 if damping is not None and damping.limit else 0))


# ---------------------------------------------------------------------------------------------
# The contact law, kernel side: ContactLaw.force / energy (granular_graph.contact).

_ENERGY_FACTOR = 1.0 / (HERTZ.exponent + 1.0)  # K delta^(n+1) / (n+1): 2/5 for Hertz


@njit(inline="always")
def contact_force(law, k, g, delta, rate):
    """``(F, F_d)``: normal force of a contact of stiffness ``k`` at overlap ``delta > 0`` closing at
    ``rate`` = d(delta)/dt, and its damping part F_d = F - F_e.

    Elastic part F_e: Hertz ``k delta**1.5``, written ``delta * sqrt(delta)`` (a square root is
    several times cheaper than a power), or Hooke ``k delta``.  An elastic law returns F_e itself:
    the arithmetic of the elastic kernels, untouched.  Damping (LAMMPS ``pair_style granular``,
    :class:`~granular_graph.contact.Damping`): ``F_d = eta rate`` with, from the per-contact
    constant ``g``, ``eta = g sqrt(delta)`` (viscoelastic: g = gamma m_eff sqrt(R_eff), so eta =
    gamma m_eff a), ``eta = g sqrt(F_e / delta)`` (tsuji: g = sqrt2 alpha(e) sqrt(m_eff); F_e / delta
    is written k sqrt(delta) for Hertz, k for Hooke) or ``eta = g`` (mass_velocity: g = damp m_eff); with ``law.limit`` the total is clipped at 0.
    """
    if law is None:  # elastic Hertz (law_bundle): a branch numba prunes when it compiles for None
        return k * delta * np.sqrt(delta), 0.0
    if law.linear == 1:
        fe = k * delta
        if law.damping == ELASTIC:
            return fe, 0.0
        if law.damping == VISCOELASTIC:
            eta = g * np.sqrt(delta)
        elif law.damping == MASS_VELOCITY:
            eta = g
        else:
            eta = g * np.sqrt(k)
    else:
        sd = np.sqrt(delta)
        fe = k * delta * sd
        if law.damping == ELASTIC:
            return fe, 0.0
        if law.damping == VISCOELASTIC:
            eta = g * sd
        elif law.damping == MASS_VELOCITY:
            eta = g
        else:
            eta = g * np.sqrt(k * sd)
    fd = eta * rate
    if law.limit == 1 and fe + fd < 0.0:
        fd = -fe
    return fe + fd, fd


@njit(inline="always")
def contact_energy(law, k, delta):
    """Recoverable energy of the contact at overlap ``delta > 0``: ``k delta^(n+1) / (n+1)``."""
    if law is None:
        return _ENERGY_FACTOR * k * delta * delta * np.sqrt(delta)
    if law.linear == 1:
        return 0.5 * k * delta * delta
    return _ENERGY_FACTOR * k * delta * delta * np.sqrt(delta)


@njit(inline="always")
def _overlap(q, c0, r):
    """``(d, delta)`` of a contact from ``q = e . (2 s + e)`` (Contacts): the centre distance
    ``d = sqrt(r^2 - c0 + q)`` and the overlap ``delta = (c0 - q) / (r + d)`` (= r - d, computed
    without subtracting two metre-sized numbers, so exactly as small as it is)."""
    d = np.sqrt(r * r - c0 + q)
    return d, (c0 - q) / (r + d)


# ---------------------------------------------------------------------------------------------
# Forces.  Every loop returns the power its damping absorbs (sum of F_d * rate, W) and, with a
# damped law, adds the damping part of every force to ``dforce`` (the exact work bookkeeping of
# velocity Verlet in run() needs it per bead).


@njit(inline="always")
def _wake(i, j, awake, bead_on, contact_on, bc_ptr, bc_pos, pblock):
    """Wake the beads i, j of a contact that closed and switch on the blocks of them and of their
    contacts (Blocks).  Threads adding one colour's forces may switch a block on at once: they all
    write 1."""
    for b in (i, j):
        if awake[b] == 0:
            awake[b] = 1
            bead_on[b // BLOCK] = 1
            for p in range(bc_ptr[b], bc_ptr[b + 1]):
                contact_on[pblock[bc_pos[p]]] = 1


@njit(cache=True, error_model="numpy")
def _contacts3(u, vel, law, contacts, force, absf, awake, dforce, on, cb_lo, cb_hi, q0, q1, bead_on, bc_ptr,
               bc_pos, pblock):
    ci, cj, ck, cr, cs, c0, cg = contacts
    damped = law is not None and law.damping != ELASTIC
    p = 0.0
    for q in range(q0, q1):  # the blocks of contacts switched on (Blocks)
        if on[q] == 0:
            continue
        for cc in range(cb_lo[q], cb_hi[q]):
            c = np.uint64(cc)  # unsigned indices: no wraparound test
            i = np.uint64(ci[c])
            j = np.uint64(cj[c])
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
                d, delta = _overlap(q, c0[c], r)
                # (the elastic law reads no rate: not computed, so the elastic loop is the old one)
                rate = -((sx + ex) * (vel[j, 0] - vel[i, 0]) + (sy + ey) * (vel[j, 1] - vel[i, 1])
                         + (sz + ez) * (vel[j, 2] - vel[i, 2])) / d if damped else 0.0
                f, fd = contact_force(law, ck[c], cg[c], delta, rate)
                s = f / d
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
                if awake[i] == 0 or awake[j] == 0:
                    _wake(i, j, awake, bead_on, on, bc_ptr, bc_pos, pblock)
                if damped:
                    p += fd * rate
                    sd = fd / d
                    dforce[i, 0] -= sd * (sx + ex)
                    dforce[i, 1] -= sd * (sy + ey)
                    dforce[i, 2] -= sd * (sz + ez)
                    dforce[j, 0] += sd * (sx + ex)
                    dforce[j, 1] += sd * (sy + ey)
                    dforce[j, 2] += sd * (sz + ez)
    return p


@njit(cache=True, error_model="numpy")
def _contacts2(u, vel, law, contacts, force, absf, awake, dforce, on, cb_lo, cb_hi, q0, q1, bead_on, bc_ptr,
               bc_pos, pblock):
    # The same law for beads confined to the plane (u has two columns).
    ci, cj, ck, cr, cs, c0, cg = contacts
    damped = law is not None and law.damping != ELASTIC
    p = 0.0
    for q in range(q0, q1):  # the blocks of contacts switched on (Blocks)
        if on[q] == 0:
            continue
        for cc in range(cb_lo[q], cb_hi[q]):
            c = np.uint64(cc)  # unsigned indices: no wraparound test
            i = np.uint64(ci[c])
            j = np.uint64(cj[c])
            if awake[i] == 0 and awake[j] == 0:
                continue  # neither bead has ever moved: the pair still just touches
            ex = u[j, 0] - u[i, 0]
            ey = u[j, 1] - u[i, 1]
            sx = cs[c, 0]
            sy = cs[c, 1]
            q = ex * (2.0 * sx + ex) + ey * (2.0 * sy + ey)
            if q < c0[c]:
                r = cr[c]
                d, delta = _overlap(q, c0[c], r)
                rate = -((sx + ex) * (vel[j, 0] - vel[i, 0]) + (sy + ey) * (vel[j, 1] - vel[i, 1])) / d if damped else 0.0
                f, fd = contact_force(law, ck[c], cg[c], delta, rate)
                s = f / d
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
                if awake[i] == 0 or awake[j] == 0:
                    _wake(i, j, awake, bead_on, on, bc_ptr, bc_pos, pblock)
                if damped:
                    p += fd * rate
                    sd = fd / d
                    dforce[i, 0] -= sd * (sx + ex)
                    dforce[i, 1] -= sd * (sy + ey)
                    dforce[j, 0] += sd * (sx + ex)
                    dforce[j, 1] += sd * (sy + ey)
    return p


@njit(cache=True, error_model="numpy")
def _walls3(u, vel, law, walls, force, absf, awake, dforce):
    wb, wn, wk, w0, wg = walls
    damped = law is not None and law.damping != ELASTIC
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
            rate = -(vel[b, 0] * nx + vel[b, 1] * ny + vel[b, 2] * nz) if damped else 0.0
            f, fd = contact_force(law, wk[w], wg[w], delta, rate)
            force[b, 0] += f * nx
            force[b, 1] += f * ny
            force[b, 2] += f * nz
            absf[b, 0] += abs(f * nx)
            absf[b, 1] += abs(f * ny)
            absf[b, 2] += abs(f * nz)
            if damped:
                p += fd * rate
                dforce[b, 0] += fd * nx
                dforce[b, 1] += fd * ny
                dforce[b, 2] += fd * nz
    return p


@njit(cache=True, error_model="numpy")
def wall_forces(u, vel, law, walls, out):
    """The normal force (N) of every single wall on its bead at (u, vel) into ``out`` (shape (w,)),
    its damping part included, as :func:`forces` applies it; 0 where the wall is open."""
    wb, wn, wk, w0, wg = walls
    damped = law is not None and law.damping != ELASTIC
    dim = u.shape[1]
    for w in range(wb.shape[0]):
        b = wb[w]
        delta = w0[w]
        rate = 0.0
        for d in range(dim):
            delta -= u[b, d] * wn[w, d]
            rate -= vel[b, d] * wn[w, d]
        out[w] = contact_force(law, wk[w], wg[w], delta, rate if damped else 0.0)[0] if delta > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _walls2(u, vel, law, walls, force, absf, awake, dforce):
    wb, wn, wk, w0, wg = walls
    damped = law is not None and law.damping != ELASTIC
    p = 0.0
    for w in range(wb.shape[0]):
        b = wb[w]
        if awake[b] == 0:
            continue
        nx = wn[w, 0]
        ny = wn[w, 1]
        delta = w0[w] - (u[b, 0] * nx + u[b, 1] * ny)
        if delta > 0.0:
            rate = -(vel[b, 0] * nx + vel[b, 1] * ny) if damped else 0.0
            f, fd = contact_force(law, wk[w], wg[w], delta, rate)
            force[b, 0] += f * nx
            force[b, 1] += f * ny
            absf[b, 0] += abs(f * nx)
            absf[b, 1] += abs(f * ny)
            if damped:
                p += fd * rate
                dforce[b, 0] += fd * nx
                dforce[b, 1] += fd * ny
    return p


_S2 = 1.0 / np.sqrt(2.0)


@njit(cache=True, error_model="numpy")
def _channels3(u, vel, law, channels, force, absf, awake, dforce, bead_on, b0, b1):
    # The v-channel of bead i: walls with normals (l + z)/sqrt2 and (-l + z)/sqrt2.
    cl, cwk, cwg = channels
    damped = law is not None and law.damping != ELASTIC
    p = 0.0
    n = u.shape[0]
    for q in range(b0, b1):  # the blocks of beads switched on (Blocks)
        if bead_on[q] == 0:
            continue
        for ii in range(q * BLOCK, min(n, (q + 1) * BLOCK)):
            i = np.uint64(ii)
            if awake[i] == 0:
                continue
            lx = cl[i, 0]
            ly = cl[i, 1]
            a = u[i, 0] * lx + u[i, 1] * ly
            b = u[i, 2]
            for sign in (1.0, -1.0):
                delta = -(sign * a + b) * _S2
                if delta > 0.0:
                    rate = -(sign * (vel[i, 0] * lx + vel[i, 1] * ly) + vel[i, 2]) * _S2 if damped else 0.0
                    fn, fd = contact_force(law, cwk[i], cwg[i], delta, rate)
                    f = fn * _S2
                    fx = sign * f * lx
                    fy = sign * f * ly
                    force[i, 0] += fx
                    force[i, 1] += fy
                    force[i, 2] += f
                    absf[i, 0] += abs(fx)
                    absf[i, 1] += abs(fy)
                    absf[i, 2] += f
                    if damped:
                        p += fd * rate
                        g = fd * _S2
                        dforce[i, 0] += sign * g * lx
                        dforce[i, 1] += sign * g * ly
                        dforce[i, 2] += g
    return p


@njit(cache=True, error_model="numpy")
def _channels2(u, vel, law, channels, force, absf, awake, dforce, bead_on, b0, b1):
    # Lateral walls with normals +l and -l: at most one is pressed.
    cl, cwk, cwg = channels
    damped = law is not None and law.damping != ELASTIC
    p = 0.0
    n = u.shape[0]
    for q in range(b0, b1):  # the blocks of beads switched on (Blocks)
        if bead_on[q] == 0:
            continue
        for ii in range(q * BLOCK, min(n, (q + 1) * BLOCK)):
            i = np.uint64(ii)
            if awake[i] == 0:
                continue
            lx = cl[i, 0]
            ly = cl[i, 1]
            s = u[i, 0] * lx + u[i, 1] * ly
            if s != 0.0:
                delta = abs(s)
                vs = vel[i, 0] * lx + vel[i, 1] * ly if damped else 0.0
                rate = vs if s > 0.0 else -vs
                fm, fdm = contact_force(law, cwk[i], cwg[i], delta, rate)
                f = -fm if s > 0.0 else fm
                fx = f * lx
                fy = f * ly
                force[i, 0] += fx
                force[i, 1] += fy
                absf[i, 0] += abs(fx)
                absf[i, 1] += abs(fy)
                if damped:
                    p += fdm * rate
                    fd = -fdm if s > 0.0 else fdm
                    dforce[i, 0] += fd * lx
                    dforce[i, 1] += fd * ly
    return p


@njit(cache=True, error_model="numpy")
def _add_forces(u, vel, law, contacts, walls, channels, force, absf, awake, dforce):
    """Add every force at (u, vel) to force / absf (and its damping part to dforce) of beads all awake;
    returns the dissipated power (W)."""
    m = contacts.i.shape[0]
    n = u.shape[0]
    # every block of every bead and contact, in index order
    nb = (m + BLOCK - 1) // BLOCK
    cb_lo = np.arange(nb) * BLOCK
    cb_hi = np.minimum(cb_lo + BLOCK, m)
    con = np.ones(nb, np.uint8)
    bon = np.ones((n + BLOCK - 1) // BLOCK, np.uint8)
    none = np.empty(0, np.int64)  # (never read: every bead is awake)
    if u.shape[1] == 3:
        p = _contacts3(u, vel, law, contacts, force, absf, awake, dforce, con, cb_lo, cb_hi, 0, nb, bon, none, none,
                       none)
        p += _channels3(u, vel, law, channels, force, absf, awake, dforce, bon, 0, bon.shape[0])
        p += _walls3(u, vel, law, walls, force, absf, awake, dforce)
    else:
        p = _contacts2(u, vel, law, contacts, force, absf, awake, dforce, con, cb_lo, cb_hi, 0, nb, bon, none, none,
                       none)
        p += _channels2(u, vel, law, channels, force, absf, awake, dforce, bon, 0, bon.shape[0])
        p += _walls2(u, vel, law, walls, force, absf, awake, dforce)
    return p


@njit(cache=True, error_model="numpy")
def forces(u, vel, law, contacts, walls, channels, force, absf, dforce):
    """Net force on every bead (``force``), the sums of |force components| (``absf``) and the
    damping part of the net force (``dforce``, left at 0 by an elastic law).

    ``u`` (displacements) and ``vel`` have 3 columns (3d mode) or 2 (2d mode); so do
    ``contacts.sep`` and ``walls.normal``.  Returns the power dissipated (W; 0 when elastic).
    """
    force[:, :] = 0.0
    absf[:, :] = 0.0
    dforce[:, :] = 0.0
    return _add_forces(u, vel, law, contacts, walls, channels, force, absf, np.ones(u.shape[0], np.uint8), dforce)


@njit(cache=True, error_model="numpy")
def particle_force(absf, out):
    """The seed's F_i of every bead from the |component| sums."""
    for i in range(absf.shape[0]):
        q = 0.0
        for a in range(absf.shape[1]):
            q += absf[i, a] ** 2
        out[i] = 0.5 * np.sqrt(q)


@njit(cache=True, error_model="numpy")
def energy(u, vel, mass, law, contacts, walls, channels):
    """Kinetic energy plus the stored energies (contact_energy) of contacts, walls and channels (J)."""
    ci, cj, ck, cr, cs, c0, cg = contacts
    wb, wn, wk, w0, wg = walls
    cl, cwk, cwg = channels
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
            delta = _overlap(q, c0[c], cr[c])[1]
            e += contact_energy(law, ck[c], delta)
    for w in range(wb.shape[0]):
        b = wb[w]
        delta = w0[w]
        for a in range(dim):
            delta -= u[b, a] * wn[w, a]
        if delta > 0.0:
            e += contact_energy(law, wk[w], delta)
    for i in range(u.shape[0]):  # the channels' two walls
        s = u[i, 0] * cl[i, 0] + u[i, 1] * cl[i, 1]
        if dim == 3:
            for sign in (1.0, -1.0):
                delta = -(sign * s + u[i, 2]) * _S2
                if delta > 0.0:
                    e += contact_energy(law, cwk[i], delta)
        else:
            delta = abs(s)
            e += contact_energy(law, cwk[i], delta)
    return e


@njit(cache=True, error_model="numpy")
def _record(g, beads, law, contacts, walls, channels, records):
    """The probe samples and the energy due at global step g (called only on such steps: a call
    passing arrays costs reference counting)."""
    pos, vel, inv_mass, mass, force, absf, awake, dforce = beads
    probes, probe_stride, probe_out, probe_count, energy_stride, energy_out, energy_count, dissipated = records
    if probe_stride > 0 and g % probe_stride == 0 and probe_count[0] < probe_out.shape[0]:
        k = probe_count[0]
        for p in range(probes.shape[0]):
            q = 0.0
            for a in range(absf.shape[1]):
                q += absf[probes[p], a] * absf[probes[p], a]
            probe_out[k, p] = 0.5 * np.sqrt(q)
        probe_count[0] = k + 1
    if energy_stride > 0 and g % energy_stride == 0 and energy_count[0] < energy_out.shape[0]:
        energy_out[energy_count[0]] = energy(pos, vel, mass, law, contacts, walls, channels) + dissipated[0]
        energy_count[0] += 1


@njit(inline="always")
def _track_block(absf, awake, trackers, t, q):
    """Advance the leading-pulse trackers of bead block q by one sample at time t (sleeping beads
    and beads whose leading pulse is recorded are left as they are)."""
    thr2, state, peak2, tpeak, left2, right2, prev2 = trackers
    dim = absf.shape[1]
    n = absf.shape[0]
    for ii in range(q * BLOCK, min(n, (q + 1) * BLOCK)):
        i = np.uint64(ii)
        s = state[i]
        if awake[i] == 0 or s == _DONE:
            continue  # asleep, or its leading pulse is recorded
        x = 0.0
        for a in range(dim):
            x += absf[i, a] * absf[i, a]
        x *= 0.25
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


@njit(cache=True, error_model="numpy")
def _trackers(absf, awake, trackers, t, bead_on, b0, b1):
    """Advance the leading-pulse trackers of the beads in the switched-on blocks b0..b1-1 by one
    sample at time t.  Sleeping beads feel nothing."""
    for q in range(b0, b1):
        if bead_on[q] != 0:
            _track_block(absf, awake, trackers, t, q)


# ---------------------------------------------------------------------------------------------
# Velocity Verlet over the blocks of awake beads and active contacts, serial or on threads.
#
# A bead that has never moved nor felt a force does nothing in a step, so the loops run only
# over the blocks (BLOCK consecutive beads, or contacts) holding an awake bead, or a contact with
# one: where the pulse has not reached, no work, while each block's loop stays a flat, vectorised
# loop in index order.  A contact that wakes a bead switches on the blocks of the bead and of its
# contacts (:func:`_wake`).
#
# Large scenes store their contacts grouped by colour (:func:`contact_colours`; Blocks.ptr): no two
# contacts of a colour share a bead, so threads add one colour's forces at once, and every bead's
# forces are summed colour after colour whatever the number of threads: the result does not
# depend on it, bit for bit (the damped work, a reassociated sum, to round-off).  A scene stored
# in index order is one "colour" [0, m): its bead forces are summed exactly as before.

#: Beads (and contacts) per block of the Verlet loops.
BLOCK = 64
_INDEX = np.int32  # contact positions in Blocks: 4 bytes each (scenes of up to 2^31 contacts)

Blocks = namedtuple("Blocks", "bead_on contact_on ptr first cb_lo cb_hi bc_ptr bc_pos pblock")
Blocks.__doc__ = """Blocks of the Verlet step: per block of BLOCK beads its flag bead_on (uint8; on: holds an awake
bead); per colour k, contacts ptr[k]:ptr[k+1] in contact blocks first[k]:first[k+1], block q
covering cb_lo[q]:cb_hi[q], its flag contact_on; per bead its contacts' positions
bc_pos[bc_ptr[i]:bc_ptr[i+1]], per contact its block pblock."""


def blocks(awake: np.ndarray, contacts: Contacts, ptr: np.ndarray) -> Blocks:
    """The :class:`Blocks` of beads flagged ``awake`` (numpy, O(n + m log m)); ``ptr``: colour boundaries."""
    n, m = len(awake), len(contacts.i)
    ci, cj = np.asarray(contacts.i, np.int64), np.asarray(contacts.j, np.int64)
    bead = np.concatenate([ci, cj])
    pos = np.concatenate([np.arange(m, dtype=np.int64)] * 2)
    order = np.argsort(bead, kind="stable")
    bc_ptr = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(bead, minlength=n), out=bc_ptr[1:])
    ptr = np.asarray(ptr, np.int64)
    size = np.diff(ptr)
    nblk = -(-size // BLOCK)
    first = np.zeros(len(ptr), np.int64)
    np.cumsum(nblk, out=first[1:])
    k_of = np.repeat(np.arange(len(size)), nblk)
    j_of = np.arange(first[-1]) - first[k_of]
    cb_lo = ptr[k_of] + j_of * BLOCK
    cb_hi = np.minimum(cb_lo + BLOCK, ptr[k_of + 1])
    k_of_pos = np.repeat(np.arange(len(size)), size)
    pblock = first[k_of_pos] + (np.arange(m) - ptr[k_of_pos]) // BLOCK
    bead_on = np.zeros(-(-n // BLOCK), np.uint8)
    bead_on[np.flatnonzero(awake) // BLOCK] = 1
    contact_on = np.zeros(len(cb_lo), np.uint8)
    contact_on[pblock[(awake[ci] != 0) | (awake[cj] != 0)]] = 1
    return Blocks(bead_on, contact_on, ptr, first, cb_lo.astype(np.int64), cb_hi.astype(np.int64), bc_ptr,
                  pos[order].astype(_INDEX), pblock.astype(_INDEX))


@njit(cache=True)
def contact_colours(n, ci, cj):
    """Greedy colouring of the contacts (pairs ci, cj of n beads) in index order: contact c gets the
    smallest colour no earlier contact of its two beads has.  A chain takes 2 colours, a junction
    of degree d at most 2 d - 1."""
    m = ci.shape[0]
    colour = np.empty(m, np.int64)
    used = np.zeros(n, np.int64)  # per bead, a bit mask of its contacts' colours
    for c in range(m):
        taken = used[ci[c]] | used[cj[c]]
        k = 0
        while taken & (1 << k):
            k += 1
        colour[c] = k
        used[ci[c]] |= 1 << k
        used[cj[c]] |= 1 << k
    return colour


def colour_order(n: int, ci: np.ndarray, cj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The contacts (pairs ci, cj of n beads) grouped by colour (:func:`contact_colours`): the stable
    order that groups them, and the colours' boundaries ptr (colour k: positions ptr[k]:ptr[k+1] of
    the grouped list).  Contacts already grouped come back in their own order: the colouring of a
    grouped list gives every contact its colour again."""
    colour = contact_colours(n, ci, cj)
    order = np.argsort(colour, kind="stable")
    ptr = np.zeros(int(colour.max()) + 2 if len(colour) else 2, np.int64)
    np.cumsum(np.bincount(colour, minlength=len(ptr) - 1), out=ptr[1:])
    return order, ptr


@njit(cache=True, error_model="numpy")
def freeze(beads, contacts, channels, trackers, blk, quiet, v2_tol, delta_tol, hold, elapsed):
    """Put quiet beads back to sleep; returns how many.

    A bead is quiet when its leading pulse is recorded (tracker done), its speed^2 is below
    ``v2_tol`` and every contact and channel wall of its overlaps by less than ``delta_tol``;
    ``quiet[i]`` counts the steps it has been so (``elapsed`` since the last call), and at ``hold``
    it is frozen: velocity and forces set to 0, asleep, held where it is.  A contact that closes on
    it wakes it again, as any sleeping bead.  Blocks left with no awake bead (no contact with an
    awake bead) are switched off.
    """
    u, vel, inv_mass, mass, force, absf, awake, dforce = beads
    ci, cj, ck, cr, cs, c0, cg = contacts
    state = trackers.state
    cl = channels.lateral
    n = u.shape[0]
    dim = u.shape[1]
    frozen = 0
    for q in range(blk.bead_on.shape[0]):
        if blk.bead_on[q] == 0:
            continue
        live = False
        for ii in range(q * BLOCK, min(n, (q + 1) * BLOCK)):
            i = np.uint64(ii)
            if awake[i] == 0:
                continue
            calm = state[i] == _DONE
            if calm:
                v2 = 0.0
                for a in range(dim):
                    v2 += vel[i, a] * vel[i, a]
                calm = v2 < v2_tol
            if calm:  # its channel walls
                s = u[i, 0] * cl[i, 0] + u[i, 1] * cl[i, 1]
                if dim == 3:
                    calm = -(s + u[i, 2]) * _S2 < delta_tol and -(-s + u[i, 2]) * _S2 < delta_tol
                else:
                    calm = abs(s) < delta_tol
            if calm:  # its contacts
                for p in range(blk.bc_ptr[i], blk.bc_ptr[i + 1]):
                    c = blk.bc_pos[p]
                    qq = 0.0
                    for a in range(dim):
                        e_a = u[cj[c], a] - u[ci[c], a]
                        qq += e_a * (2.0 * cs[c, a] + e_a)
                    if qq < c0[c] and _overlap(qq, c0[c], cr[c])[1] >= delta_tol:
                        calm = False
                        break
            if not calm:
                quiet[i] = 0
                live = True
                continue
            quiet[i] += elapsed
            if quiet[i] < hold:
                live = True
                continue
            awake[i] = 0
            quiet[i] = 0
            frozen += 1
            for a in range(dim):
                vel[i, a] = 0.0
                force[i, a] = 0.0
                absf[i, a] = 0.0
                if dforce.shape[0]:
                    dforce[i, a] = 0.0
        if not live:
            blk.bead_on[q] = 0
    if frozen:
        for q in range(blk.contact_on.shape[0]):
            if blk.contact_on[q] == 0:
                continue
            live = False
            for c in range(blk.cb_lo[q], blk.cb_hi[q]):
                if awake[ci[c]] != 0 or awake[cj[c]] != 0:
                    live = True
                    break
            if not live:
                blk.contact_on[q] = 0
    return frozen


@njit(cache=True, fastmath={"reassoc", "nsz", "contract"})
def _kick_work(df, vf, hm, ff, lo, hi):
    """Sum of F_d . (v_old + v_new) over the components lo..hi-1 of a half kick v_new = v_old + hm F,
    written df (2 v_old + hm F) so that it is read before the kick: a reduction the compiler may
    vectorise (reassociated: the work is booked to round-off, not in one fixed order)."""
    w = 0.0
    for kk in range(lo, hi):
        k = np.uint64(kk)
        w += df[k] * (2.0 * vf[k] + hm[k] * ff[k])
    return w


@njit(inline="always")
def _kick_block(vf, ff, df, hm, damped, lo, hi):
    """Components lo..hi-1: a half kick; returns its work (damped laws, else 0)."""
    w = _kick_work(df, vf, hm, ff, lo, hi) if damped else 0.0
    for kk in range(lo, hi):
        k = np.uint64(kk)
        vf[k] += hm[k] * ff[k]
    return w


@njit(inline="always")
def _kick_drift_block(pf, vf, ff, af, df, hm, dt, damped, lo, hi):
    """Components lo..hi-1: the first half kick, the drift, the force accumulators cleared; returns the
    kick's work (damped laws, else 0)."""
    w = _kick_work(df, vf, hm, ff, lo, hi) if damped else 0.0
    for kk in range(lo, hi):
        k = np.uint64(kk)
        vf[k] += hm[k] * ff[k]
        pf[k] += dt * vf[k]
        ff[k] = 0.0
        af[k] = 0.0
    if damped:
        for kk in range(lo, hi):
            df[np.uint64(kk)] = 0.0
    return w


@njit(cache=True, error_model="numpy")
def _kick_drift(pf, vf, ff, af, df, hm, dt, damped, dim, bead_on, b0, b1):
    """Bead blocks b0..b1-1 switched on: first half kick, drift, accumulators cleared (flat loops over
    their components, which vectorise); returns the kick work (damped laws)."""
    nd = pf.shape[0]
    w = 0.0
    for q in range(b0, b1):
        if bead_on[q] != 0:
            lo = q * BLOCK * dim
            w += _kick_drift_block(pf, vf, ff, af, df, hm, dt, damped, lo, min(nd, lo + BLOCK * dim))
    return w


@njit(cache=True, error_model="numpy")
def _kick(vf, ff, df, hm, damped, dim, bead_on, b0, b1):
    """Bead blocks b0..b1-1 switched on: second half kick; returns the kick work (damped laws)."""
    nd = vf.shape[0]
    w = 0.0
    for q in range(b0, b1):
        if bead_on[q] != 0:
            lo = q * BLOCK * dim
            w += _kick_block(vf, ff, df, hm, damped, lo, min(nd, lo + BLOCK * dim))
    return w


@njit(cache=True, error_model="numpy")
def _kick_track_drift(pf, vf, ff, af, df, hm, dt, damped, dim, bead_on, b0, b1, absf, awake, trackers, t, w2):
    """One step's end and the next one's start in one pass over the switched-on bead blocks b0..b1-1:
    the second half kick, the trackers' sample at time t, then the next step's first half kick,
    drift and cleared accumulators.

    Every component and every tracker sees exactly the operations, in the order, of
    :func:`_kick`, :func:`_trackers` and :func:`_kick_drift` run one after the other (each touches
    only its own bead's numbers), so the state is theirs bit for bit; the two kick works are summed
    block by block as they sum them (this step's returned, the next step's added to ``w2[0]``).
    One pass reads the velocities, forces and half-kick factors once instead of twice, and the
    |force| sums (``absf``, the (n, dim) view of ``af``) while they are in cache: on a scene larger
    than the cache the step streams less memory.
    """
    nd = pf.shape[0]
    w = 0.0
    wn = 0.0
    for q in range(b0, b1):
        if bead_on[q] != 0:
            lo = q * BLOCK * dim
            hi = min(nd, lo + BLOCK * dim)
            w += _kick_block(vf, ff, df, hm, damped, lo, hi)
            _track_block(absf, awake, trackers, t, q)
            wn += _kick_drift_block(pf, vf, ff, af, df, hm, dt, damped, lo, hi)
    w2[0] += wn
    return w


@njit(inline="always")
def _chunk(t, nchunk, lo, hi):
    return lo + (t * (hi - lo)) // nchunk, lo + ((t + 1) * (hi - lo)) // nchunk


@njit(cache=True, parallel=True, error_model="numpy")
def _kick_drift_par(pf, vf, ff, af, df, hm, dt, damped, dim, bead_on, nchunk):
    w = np.zeros(nchunk)
    for t in prange(nchunk):
        a, b = _chunk(t, nchunk, 0, bead_on.shape[0])
        w[t] = _kick_drift(pf, vf, ff, af, df, hm, dt, damped, dim, bead_on, a, b)
    return w.sum()


@njit(cache=True, parallel=True, error_model="numpy")
def _kick_par(vf, ff, df, hm, damped, dim, bead_on, nchunk):
    w = np.zeros(nchunk)
    for t in prange(nchunk):
        a, b = _chunk(t, nchunk, 0, bead_on.shape[0])
        w[t] = _kick(vf, ff, df, hm, damped, dim, bead_on, a, b)
    return w.sum()


@njit(cache=True, parallel=True, error_model="numpy")
def _kick_track_drift_par(pf, vf, ff, af, df, hm, dt, damped, dim, bead_on, absf, awake, trackers, t, w2, nchunk):
    w = np.zeros(nchunk)
    wn = np.zeros((nchunk, 1))
    for k in prange(nchunk):
        a, b = _chunk(k, nchunk, 0, bead_on.shape[0])
        w[k] = _kick_track_drift(pf, vf, ff, af, df, hm, dt, damped, dim, bead_on, a, b, absf, awake, trackers, t,
                                 wn[k])
    w2[0] += wn[:, 0].sum()
    return w.sum()


@njit(inline="always")
def _contact_blocks(u, vel, law, contacts, force, absf, awake, dforce, blk, q0, q1):
    """The contact blocks q0..q1-1 (of one colour) on this thread, in 2d or 3d."""
    if u.shape[1] == 3:
        _contacts3(u, vel, law, contacts, force, absf, awake, dforce, blk.contact_on, blk.cb_lo, blk.cb_hi, q0, q1,
                   blk.bead_on, blk.bc_ptr, blk.bc_pos, blk.pblock)
    else:
        _contacts2(u, vel, law, contacts, force, absf, awake, dforce, blk.contact_on, blk.cb_lo, blk.cb_hi, q0, q1,
                   blk.bead_on, blk.bc_ptr, blk.bc_pos, blk.pblock)


@njit(inline="always")
def _channel_blocks(u, vel, law, channels, force, absf, awake, dforce, bead_on, b0, b1):
    """The channels of the bead blocks b0..b1-1 on this thread, in 2d or 3d."""
    if u.shape[1] == 3:
        _channels3(u, vel, law, channels, force, absf, awake, dforce, bead_on, b0, b1)
    else:
        _channels2(u, vel, law, channels, force, absf, awake, dforce, bead_on, b0, b1)


@njit(inline="always")
def _single_walls(u, vel, law, walls, force, absf, awake, dforce):
    """Every single wall (backings, sensors), in 2d or 3d."""
    if u.shape[1] == 3:
        _walls3(u, vel, law, walls, force, absf, awake, dforce)
    else:
        _walls2(u, vel, law, walls, force, absf, awake, dforce)


@njit(cache=True, parallel=True, error_model="numpy")
def _contacts_par(u, vel, law, contacts, force, absf, awake, dforce, blk, q0, q1, nchunk):
    """One colour's contact blocks q0..q1-1 on the threads (no two contacts share a bead)."""
    for t in prange(nchunk):
        a, b = _chunk(t, nchunk, q0, q1)
        _contact_blocks(u, vel, law, contacts, force, absf, awake, dforce, blk, a, b)


@njit(cache=True, parallel=True, error_model="numpy")
def _channels_par(u, vel, law, channels, force, absf, awake, dforce, bead_on, nchunk):
    for t in prange(nchunk):
        a, b = _chunk(t, nchunk, 0, bead_on.shape[0])
        _channel_blocks(u, vel, law, channels, force, absf, awake, dforce, bead_on, a, b)


@njit(cache=True, parallel=True, error_model="numpy")
def _trackers_par(absf, awake, trackers, t, bead_on, nchunk):
    for k in prange(nchunk):
        a, b = _chunk(k, nchunk, 0, bead_on.shape[0])
        _trackers(absf, awake, trackers, t, bead_on, a, b)


@njit(cache=True)
def half_kicks(inv_mass, dt, dim):
    """Velocity Verlet's half-kick factor dt / (2 m) of every component, shape (n * dim,): one per
    component of the flat state, so that the kicks are flat loops the compiler vectorises."""
    n = inv_mass.shape[0]
    hm = np.empty(n * dim)
    for i in range(n):
        for a in range(dim):
            hm[i * dim + a] = 0.5 * dt * inv_mass[i]
    return hm


@njit(cache=True, error_model="numpy")
def _verlet(n_steps, dt, t0, step0, beads, law, contacts, walls, channels, trackers, records, blk, threads):
    """Velocity Verlet over the blocks (notes above), on ``threads`` threads when > 1.

    A damped law sees the half-step velocity (as LAMMPS's velocity Verlet does): first order in
    the damping.  The work of the damping forces is booked exactly as the kicks do it: a half kick
    dv = (dt/2m) F changes the kinetic energy by (dt/2) F . (v_old + v_new) / 2, of which F_d's
    share is dissipated.
    """
    pos, vel, inv_mass, mass, force, absf, awake, dforce = beads
    probe_stride, energy_stride, dissipated = records.probe_stride, records.energy_stride, records.dissipated
    n = pos.shape[0]
    dim = pos.shape[1]
    t = t0
    nd = n * dim
    pf = pos.reshape(nd)
    vf = vel.reshape(nd)
    ff = force.reshape(nd)
    af = absf.reshape(nd)
    df = dforce.reshape(dforce.shape[0] * dim)  # empty for an elastic law (never read)
    damped = law is not None and law.damping != ELASTIC
    hm = half_kicks(inv_mass, dt, dim)
    par = threads > 1
    on = blk.bead_on
    nbb = on.shape[0]
    first = blk.first
    # Between two steps of this call that record nothing, the second half kick, the trackers and the
    # next first half kick run as one pass (_kick_track_drift, the same arithmetic); the last step and
    # the recording ones end as the step does, so the state on exit (and at a record) is the step's.
    fused = False  # this step's first half kick and drift done by the previous step's fused pass
    w_next = np.zeros(1)
    for step in range(n_steps):
        t = (step0 + step + 1) * dt  # from the global step: the same time however the run is split
        if fused:
            w = w_next[0]
            w_next[0] = 0.0
        elif par:
            w = _kick_drift_par(pf, vf, ff, af, df, hm, dt, damped, dim, on, threads)
        else:
            w = _kick_drift(pf, vf, ff, af, df, hm, dt, damped, dim, on, 0, nbb)
        for k in range(first.shape[0] - 1):  # colour after colour
            q0 = first[k]
            q1 = first[k + 1]
            if par and q1 - q0 >= 4 * threads:
                _contacts_par(pos, vel, law, contacts, force, absf, awake, dforce, blk, q0, q1, threads)
            else:
                _contact_blocks(pos, vel, law, contacts, force, absf, awake, dforce, blk, q0, q1)
        if par:
            _channels_par(pos, vel, law, channels, force, absf, awake, dforce, on, threads)
        else:
            _channel_blocks(pos, vel, law, channels, force, absf, awake, dforce, on, 0, nbb)
        if walls.bead.shape[0]:
            _single_walls(pos, vel, law, walls, force, absf, awake, dforce)
        g = step0 + step + 1
        record = (probe_stride > 0 and g % probe_stride == 0) or (energy_stride > 0 and g % energy_stride == 0)
        fused = not record and step < n_steps - 1
        if fused and par:
            w += _kick_track_drift_par(pf, vf, ff, af, df, hm, dt, damped, dim, on, absf, awake, trackers, t, w_next,
                                       threads)
        elif fused:
            w += _kick_track_drift(pf, vf, ff, af, df, hm, dt, damped, dim, on, 0, nbb, absf, awake, trackers, t,
                                   w_next)
        elif par:
            w += _kick_par(vf, ff, df, hm, damped, dim, on, threads)
            _trackers_par(absf, awake, trackers, t, on, threads)
        else:
            w += _kick(vf, ff, df, hm, damped, dim, on, 0, nbb)
            _trackers(absf, awake, trackers, t, on, 0, nbb)
        if damped:
            dissipated[0] -= 0.25 * dt * w
        if record:
            _record(g, beads, law, contacts, walls, channels, records)
    return t


_RK4_WEIGHTS = 6.0  # the sum of classical RK4's stage weights 1, 2, 2, 1


@njit(cache=True, error_model="numpy")
def run(method, n_steps, dt, t0, step0, beads, law, contacts, walls, channels, trackers, records, blocks,
        threads):
    """Advance ``n_steps`` steps from time ``t0`` (global step ``step0``); returns the new time.

    ``beads.force`` / ``beads.absf`` must hold the forces at the state on entry (they do on
    exit); ``trackers.prev2`` holds the squared particle forces of the beads whose leading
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
    if method == VERLET:
        return _verlet(n_steps, dt, t0, step0, beads, law, contacts, walls, channels, trackers, records, blocks,
                       threads)
    pos, vel, inv_mass, mass, force, absf, awake, dforce = beads
    probes, probe_stride, probe_out, probe_count, energy_stride, energy_out, energy_count, dissipated = records
    n = pos.shape[0]
    dim = pos.shape[1]
    t = t0
    h = 0.5 * dt
    damped = law is not None and law.damping != ELASTIC
    awake[:] = 1
    every = np.ones((n + BLOCK - 1) // BLOCK, np.uint8)
    x0 = np.empty_like(pos)
    v0 = np.empty_like(vel)
    kx = np.empty_like(pos)
    kv = np.empty_like(vel)
    for step in range(n_steps):
        t = (step0 + step + 1) * dt  # from the global step: the same time however the run is split
        # Classical RK4 on (x, v): four force evaluations, weights 1, 2, 2, 1.
        for i in range(n):
            for a in range(dim):
                x0[i, a] = pos[i, a]
                v0[i, a] = vel[i, a]
                kx[i, a] = vel[i, a]
                kv[i, a] = force[i, a] * inv_mass[i]
        pw = 0.0
        if damped:  # the power at the stage-1 state (the forces on entry are those of this state)
            pw = forces(pos, vel, law, contacts, walls, channels, force, absf, dforce)
        for stage in range(3):
            c = h if stage < 2 else dt
            for i in range(n):
                for a in range(dim):
                    pos[i, a] = x0[i, a] + c * vel[i, a]
                    vel[i, a] = v0[i, a] + c * force[i, a] * inv_mass[i]
            wgt = 2.0 if stage < 2 else 1.0
            pw += wgt * forces(pos, vel, law, contacts, walls, channels, force, absf, dforce)
            for i in range(n):
                for a in range(dim):
                    kx[i, a] += wgt * vel[i, a]
                    kv[i, a] += wgt * force[i, a] * inv_mass[i]
        for i in range(n):
            for a in range(dim):
                pos[i, a] = x0[i, a] + dt / _RK4_WEIGHTS * kx[i, a]
                vel[i, a] = v0[i, a] + dt / _RK4_WEIGHTS * kv[i, a]
        forces(pos, vel, law, contacts, walls, channels, force, absf, dforce)
        if damped:
            dissipated[0] += dt / _RK4_WEIGHTS * pw
        _trackers(absf, awake, trackers, t, every, 0, every.shape[0])
        g = step0 + step + 1
        if (probe_stride > 0 and g % probe_stride == 0) or (energy_stride > 0 and g % energy_stride == 0):
            _record(g, beads, law, contacts, walls, channels, records)
    return t
