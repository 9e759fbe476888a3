r"""Graph -> flat arrays: the one place that knows both the scene and the DEM.

Contract
--------
:func:`build_model` turns a validated scene into a frozen :class:`DemModel` of
numpy arrays (positions, velocities, masses, radii, contact pairs with their
Hertz stiffness, walls) that the numba kernels integrate without ever seeing a
graph.  Beads start with zero overlap everywhere; a geometry in which two
beads overlap is refused, naming both beads.

Beads
    Every junction bead (at its node's ``pos``, z = 0) and every chain bead
    (:meth:`~granular_graph.network.Layout.chain_beads`), then the beads the
    DEM adds: a **striker** behind each source (``source="striker"``; a source's
    ``time`` puts it that much free flight further back), **ghost**
    beads carrying an injected ideal solitary wave (``source="inject"``), and
    **extension** beads beyond each exit (``exit="extend"``).

Contacts
    Neighbours along every chain, each junction bead with the end bead of every
    chain it joins, plus every other pair that starts within ``contact_gap``
    bead diameters of touching (branches close to a junction).  The list is
    fixed for the run: displacements stay far below a diameter.

Walls (immovable bodies of infinite radius, material ``wall``)
    ``3d`` (the seed's v-channel): every bead rests in two planes through its
    chain's axis, at 45 degrees to the network plane, touching it.  ``2d``
    (beads in the plane): two lateral walls along the axis, touching the bead.
    A junction bead's channel runs along its main axis (a split's incoming
    chain, a merge's outgoing chain, a corner's bisector); a corner bead is
    also backed on the outside of its bend by a wall normal to the bisector.
    Each wall acts on its own bead only, so channels never cut other chains.
    ``exit="sensor"`` adds a flat sensor wall (material ``sensor``) touching
    each exit bead on its far side.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from .. import checks
from ..contact import HERTZ, ContactLaw, as_damping, bead_bead_stiffness, bead_wall_stiffness
from ..errors import DemOptionError, ExcitationError, GeometryError, GranularGraphError, MaterialError, SourceError
from ..excitation import MAX_SOUND_SPEED_FRACTION, bar_sound_speed, hertz_amplitude_limit, resolve_source, striker_velocity_for
from ..materials import MATERIALS, VEROCLEAR, Bead, Material, get_material
from ..network import NODE_KINDS, OVERLAP_RTOL, check_excitation, check_overlaps, describe_bead, validated_layout
from . import stepper as _stepper
from .kernels import Channels, Contacts, Walls, colour_order, law_bundle
from .wave import CONTACT_TIME_FACTOR, contact_time, discrete_wave_profile

__all__ = ["DemModel", "build_model", "amplitude_range", "MODES", "SOURCES", "EXITS", "MIN_AMPLITUDE",
           "MAX_SOUND_SPEED_FRACTION"]

MODES = ("3d", "2d")
SOURCES = ("striker", "inject")
EXITS = ("free", "sensor", "extend")

MIN_AMPLITUDE = 1e-100
"""N: the weakest incident pulse the DEM takes.  A Hertz chain is scale-invariant (overlaps ~ F^(2/3),
times ~ F^(-1/6)) and the runs reproduce that to 1e-12 down to 1e-150 N; far below, energies
(~ F^(5/3)) and the contact time underflow (1e-300 N ran into a division by zero)."""
_POSITION_RESOLUTION = 1e-6
"""A striker's start coordinate must resolve its contact's peak overlap to this fraction (float64 round-off)."""


def amplitude_range(bead: Bead) -> tuple[float, float]:
    """The incident amplitudes (N) the DEM takes on chains of ``bead``: from :data:`MIN_AMPLITUDE`
    to the pulse of a striker at :data:`MAX_SOUND_SPEED_FRACTION` of the beads' sound speed.

    Examples
    --------
    >>> from granular_graph.materials import DEFAULT_BEAD
    >>> [float(f"{f:.3g}") for f in amplitude_range(DEFAULT_BEAD)]
    [1e-100, 14700.0]
    """
    return MIN_AMPLITUDE, hertz_amplitude_limit(bead)


def _check_dem_excitation(s, bead: Bead, exc) -> None:
    """Refuse a source pulse the DEM cannot resolve (underflow) or the Hertz law cannot describe."""
    lo, hi = amplitude_range(bead)
    if lo <= exc.amplitude <= hi:
        return
    given = (f"amplitude {exc.amplitude:.3g} N" if exc.given == "amplitude"
             else f"striker velocity {exc.striker_velocity:.3g} m/s")
    why = (f"above {100 * MAX_SOUND_SPEED_FRACTION:g} % of the beads' sound speed ({bar_sound_speed(bead):.4g} m/s) "
           "the Hertz contact ignores the elastic waves that carry off several % of an impact's energy"
           if exc.amplitude > hi else f"below {lo:g} N the DEM's forces and energies underflow")
    raise ExcitationError(
        f"source {s!r}: {given} is outside the DEM's range for {bead.material.name} beads of D = {bead.diameter:g} m: "
        f"amplitude {lo:g} to {hi:.4g} N (striker velocity {striker_velocity_for(bead, lo):.3g} to "
        f"{striker_velocity_for(bead, hi):.4g} m/s); {why}"
    )


def _check_flight(s, bead: Bead, source_bead: Bead, exc, start: float) -> None:
    """Refuse a source ``time`` whose free flight puts the striker where float64 cannot resolve its contact."""
    v = exc.striker_velocity
    mu = bead.mass * source_bead.mass / (bead.mass + source_bead.mass)
    delta = contact_time(mu, bead_bead_stiffness(bead, source_bead), v) * v / CONTACT_TIME_FACTOR
    limit = _POSITION_RESOLUTION * delta / np.finfo(float).eps
    if start + v * exc.impact > limit:
        raise ExcitationError(
            f"source {s!r}: time = {exc.impact:.3g} s puts its striker {v * exc.impact:.3g} m back (free flight at "
            f"{v:.3g} m/s), too far for float64 positions to resolve its contact overlap of {delta:.3g} m; "
            f"give time <= {max(0.0, limit - start) / v:.3g} s"
        )


def _material(key: str, value, optional: bool = False):
    """A Material from a Material or a preset name (``wall="veroclear"``)."""
    if isinstance(value, Material) or (optional and value is None):
        return value
    if isinstance(value, str):
        try:
            return get_material(value)
        except MaterialError:
            pass
    raise DemOptionError(
        f"{key} must be a Material or a preset name ({', '.join(sorted(MATERIALS))}), got {value!r}"
    )


@dataclass(frozen=True)
class DemModel:
    """A scene as flat arrays (SI units; ``n`` beads, ``m`` contacts, ``w`` walls).

    Attributes
    ----------
    mode : str
        ``"3d"`` or ``"2d"``.
    pos : ndarray, shape (n, 3)
        Reference bead centres (z = 0 in the network plane): every pair in
        contact just touches.
    disp, vel : ndarray, shape (n, 3)
        Initial displacements from ``pos`` (non-zero only for the pre-compressed
        beads of an injected wave) and velocities.
    mass, radius : ndarray, shape (n,)
        (``radius``: a property, from the bead kinds.)
    contact_i, contact_j : ndarray of int64, shape (m,)
        Every pair in contact once, i < j, sorted by i then j; in a scene of at least
        :data:`~granular_graph.dem.stepper.PARALLEL_BEADS` beads grouped by colour instead (no two
        pairs of a colour share a bead; by i then j within a colour), the order its stepper runs them in.
    contact_k : ndarray, shape (m,)
        Hertz stiffness K_ij (F = K delta^(3/2)).
    contact_r : ndarray, shape (m,)
        R_i + R_j, the centre distance below which the pair overlaps.
    contact_sep : ndarray, shape (m, 3)
        Reference separation pos[j] - pos[i] (a property: made on access, not stored).
    contact_touch : ndarray of bool, shape (m,)
        Pairs that touch at rest (up to round-off in their positions).
    wall_bead : ndarray of int64, shape (w,)
    wall_normal : ndarray, shape (w, 3)
        Unit normal pointing from the wall into its bead.
    wall_k : ndarray, shape (w,)
        Stiffness of every wall contact.
    wall_overlap : ndarray, shape (w,)
        Reference overlap (0: walls touch their beads); delta = overlap - normal . u.
        These are the single walls: corner backings and sensors.
    lateral, channel_k : ndarray, shapes (n, 2) and (n,)
        Every bead's channel: the in-plane unit vector across its axis and the
        bead-wall stiffness (``channel_lateral``: the same vectors as (n, 3), z = 0, made on access).  In 3d its two walls have normals (+-l + z) / sqrt 2
        (the seed's v-channel), in 2d +-l; both touch the bead at rest.
    contact_g, wall_g, channel_g : ndarray, shapes (m,), (w,), (n,)
        The damping constant of every contact, wall and channel
        (:meth:`~granular_graph.contact.Damping.contact_coefficient` of its
        reduced mass and radius; a wall has infinite mass and radius); 0 when elastic.
    beads : BeadKinds
        Per bead, its :class:`~granular_graph.materials.Bead` (a sequence: the scene's
        distinct beads, ``beads.kinds``, and per bead its kind, ``beads.index``).
    labels : BeadLabels
        Per bead (a sequence, each label made on access): ``("node", id)``, ``("chain", (u, v), k)``,
        ``("striker", source)``, ``("ghost", source, k)`` or ``("extension", exit, k)``.
        Junction beads come first, in node order, then every chain's beads, then the beads the DEM adds.
    node_bead : dict
        Node id -> bead index.
    chain_beads : ChainBeads
        ``(u, v)`` -> int64 array of its beads' indices, in order from u (a mapping; a
        chain's beads are contiguous).
    law : ContactLaw
        The contact law (default the elastic Hertz law).
    """

    mode: str
    pos: np.ndarray
    disp: np.ndarray
    vel: np.ndarray
    mass: np.ndarray
    contact_i: np.ndarray
    contact_j: np.ndarray
    contact_k: np.ndarray
    contact_r: np.ndarray
    contact_touch: np.ndarray
    wall_bead: np.ndarray
    wall_normal: np.ndarray
    wall_k: np.ndarray
    wall_overlap: np.ndarray
    lateral: np.ndarray
    channel_k: np.ndarray
    contact_g: np.ndarray
    wall_g: np.ndarray
    channel_g: np.ndarray
    labels: BeadLabels
    beads: BeadKinds
    node_bead: dict
    chain_beads: ChainBeads
    settings: dict = field(default_factory=dict)
    law: ContactLaw = HERTZ

    @property
    def n_beads(self) -> int:
        return len(self.mass)

    @property
    def radius(self) -> np.ndarray:
        """Bead radii (m), shape (n,) (made on access from the bead kinds)."""
        return self.beads.table(lambda b: b.radius)

    @property
    def contact_sep(self) -> np.ndarray:
        """Reference separation ``pos[contact_j] - pos[contact_i]``, shape (m, 3) (made on access)."""
        return self.pos[self.contact_j] - self.pos[self.contact_i]

    @property
    def channel_lateral(self) -> np.ndarray:
        """:attr:`lateral` as (n, 3) vectors, z = 0 (made on access)."""
        return np.column_stack([self.lateral, np.zeros(len(self.lateral))])

    def describe(self, i: int) -> str:
        """A bead's label in words, for messages."""
        return describe_bead(self.labels[i])

    def kernel_arrays(self):
        """``(u, vel, Law, Contacts, Walls, Channels)`` for the kernels (:mod:`~granular_graph.dem.kernels`),
        with 3 columns in 3d mode and 2 in 2d mode.  ``u`` and ``vel`` may share memory with
        ``disp`` / ``vel``: copy them before integrating (:class:`~granular_graph.dem.stepper.Stepper` does)."""
        dim = 3 if self.mode == "3d" else 2  # 2d: beads never leave the plane
        cols = lambda a: np.ascontiguousarray(a[:, :dim])  # noqa: E731
        sep = self.pos[self.contact_j, :dim] - self.pos[self.contact_i, :dim]  # z = 0: the same |sep|^2
        c0 = self.contact_r**2 - np.einsum("ij,ij->i", sep, sep)
        c0[self.contact_touch] = 0.0  # touching pairs: exactly no overlap at rest
        contacts = Contacts(self.contact_i, self.contact_j, self.contact_k, self.contact_r, sep, c0,
                            self.contact_g)
        walls = Walls(self.wall_bead, cols(self.wall_normal), self.wall_k, self.wall_overlap, self.wall_g)
        channels = Channels(np.ascontiguousarray(self.lateral), self.channel_k, self.channel_g)
        return cols(self.disp), cols(self.vel), law_bundle(self.law), contacts, walls, channels


def _unit(x, y):
    n = math.hypot(x, y)
    return x / n, y / n


class BeadLabels(Sequence):
    """Per bead, its label (:attr:`DemModel.labels`), made on demand from a few numbers per chain.

    Beads are numbered junction beads first (in node order), then the beads of every chain (in edge
    order, each chain's beads contiguous from ``u`` on), then the beads the DEM adds (strikers,
    ghosts, extensions), whose labels are kept as they are.  A tuple of 10^6 labels would take
    ~80 bytes a bead; this takes ~16 bytes a chain.
    """

    __slots__ = ("_nodes", "_chains", "_start", "_extra")

    def __init__(self, nodes, chains, start, extra):
        self._nodes = nodes  # node ids, in bead order
        self._chains = chains  # (u, v) of every chain, in bead order
        self._start = start  # int64 (len(chains) + 1,): each chain's first bead, then the first added bead
        self._extra = extra  # labels of the added beads

    def __len__(self) -> int:
        return int(self._start[-1]) + len(self._extra)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return tuple(self[k] for k in range(*i.indices(len(self))))
        i = operator.index(i)
        n = len(self)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(f"bead {i} out of range for {n} beads")
        if i < len(self._nodes):
            return ("node", self._nodes[i])
        if i >= self._start[-1]:
            return self._extra[i - int(self._start[-1])]
        c = int(np.searchsorted(self._start, i, side="right")) - 1
        return ("chain", self._chains[c], i - int(self._start[c]))

    def __iter__(self):
        for n in self._nodes:
            yield ("node", n)
        for c, e in enumerate(self._chains):
            for k in range(int(self._start[c + 1] - self._start[c])):
                yield ("chain", e, k)
        yield from self._extra

    def __eq__(self, other):
        return isinstance(other, (BeadLabels, tuple, list)) and len(self) == len(other) and all(
            a == b for a, b in zip(self, other))

    __hash__ = None

    def __repr__(self) -> str:
        return f"BeadLabels({len(self)} beads: {len(self._nodes)} junction, {len(self._chains)} chains, " \
               f"{len(self._extra)} added)"

    def added(self):
        """``(bead index, label)`` of the beads the DEM adds (strikers, ghosts, extensions), in order."""
        first = int(self._start[-1])
        return ((first + k, lab) for k, lab in enumerate(self._extra))


class ChainBeads(Mapping):
    """``(u, v)`` -> int64 array of the chain's bead indices, in order from ``u`` (:attr:`DemModel.chain_beads`);
    each chain's beads are contiguous, so the arrays are made on access from two numbers a chain."""

    __slots__ = ("_at", "_start")

    def __init__(self, chains, start):
        self._at = {e: c for c, e in enumerate(chains)}
        self._start = start

    def __getitem__(self, e) -> np.ndarray:
        c = self._at[e]
        return np.arange(self._start[c], self._start[c + 1], dtype=np.int64)

    def __iter__(self):
        return iter(self._at)

    def __len__(self) -> int:
        return len(self._at)

    def __contains__(self, e) -> bool:
        return e in self._at

    @property
    def start(self) -> np.ndarray:
        """int64 (chains + 1,): every chain's first bead, in the order of iteration, then the end of the last."""
        return self._start

    def __repr__(self) -> str:
        return f"ChainBeads({len(self)} chains)"


class BeadKinds(Sequence):
    """Per bead, its :class:`~granular_graph.materials.Bead` (:attr:`DemModel.beads`): the scene's few bead
    kinds and one small integer a bead."""

    __slots__ = ("kinds", "index")

    def __init__(self, kinds: tuple, index: np.ndarray):
        self.kinds = kinds  # the distinct beads
        self.index = index  # per bead, its kind in ``kinds``

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return tuple(self.kinds[k] for k in self.index[i])
        return self.kinds[self.index[i]]

    def __iter__(self):
        kinds = self.kinds
        return (kinds[k] for k in self.index.tolist())

    def __eq__(self, other):
        return isinstance(other, (BeadKinds, tuple, list)) and len(self) == len(other) and all(
            a == b for a, b in zip(self, other))

    __hash__ = None

    def __repr__(self) -> str:
        return f"BeadKinds({len(self)} beads of {len(self.kinds)} kinds)"

    def table(self, f) -> np.ndarray:
        """``f(bead)`` of every bead, evaluated once a kind (float64, shape (n,))."""
        return np.array([f(b) for b in self.kinds], dtype=float).reshape(-1)[self.index]


class _Beads:
    """The bead table, grown in blocks: junction beads, chain beads (arrays), the beads the DEM adds."""

    def __init__(self):
        self.blocks = []  # (pos (k, 2), vel (k, 2), kind (k,), axis (k, 2))
        self.n = 0
        self.kinds: dict = {}  # Bead -> its index
        self.rows = []  # beads added one at a time, flushed into a block
        self.added = []  # labels of the beads the DEM adds

    def kind(self, bead: Bead) -> int:
        return self.kinds.setdefault(bead, len(self.kinds))

    def add_block(self, pos, kind, axis):
        self._flush()
        k = len(pos)
        self.blocks.append((pos, np.zeros((k, 2)), kind, axis))
        self.n += k
        return self.n - k

    def add(self, xy, bead: Bead, label, axis, vel=(0.0, 0.0)):
        self.rows.append(((xy[0], xy[1]), (vel[0], vel[1]), self.kind(bead), axis))
        if label[0] not in ("node", "chain"):
            self.added.append(label)
        self.n += 1
        return self.n - 1

    def _flush(self):
        if self.rows:
            pos, vel, kind, axis = zip(*self.rows)
            self.blocks.append((np.array(pos, dtype=float), np.array(vel, dtype=float), np.array(kind),
                                np.array(axis, dtype=float)))
            self.rows = []

    def arrays(self):
        """``pos`` and ``vel`` (n, 3; z = 0), the bead kinds (tuple), per bead its kind, and channel axis (n, 2)."""
        self._flush()
        cat = lambda j, shape: (np.concatenate([b[j] for b in self.blocks]) if self.blocks  # noqa: E731
                                else np.zeros(shape))
        n = self.n
        pos, vel = np.zeros((n, 3)), np.zeros((n, 3))  # calloc: z = 0 and beads at rest cost no pages
        pos[:, :2] = cat(0, (0, 2))
        v = cat(1, (0, 2))
        moving = np.nonzero(np.any((v != 0.0) | np.signbit(v), axis=1))[0]  # -0.0 kept as it was
        vel[moving, :2] = v[moving]
        kinds = tuple(self.kinds)
        kind = cat(2, (0,)).astype(np.uint8 if len(kinds) <= 256 else np.int32)
        return pos, vel, kinds, kind, cat(3, (0, 2))


def _solitary_profile(bead: Bead, amplitude: float):
    """Overlaps (behind the peak bead first) and velocities of an ideal discrete solitary wave.

    Taken from a short 1D run of the kernels themselves (:mod:`~granular_graph.dem.wave`),
    scaled exactly by the Hertz chain's symmetry (overlap ~ F^(2/3), velocity ~ F^(5/6)).
    """
    overlaps, velocities, f_ref = discrete_wave_profile(bead)
    s = amplitude / f_ref
    return overlaps * s**HERTZ.strain_exponent, velocities * s**HERTZ.velocity_exponent


def _chain_block(B: _Beads, L, chains) -> np.ndarray:
    """Add the beads of every chain (:meth:`~granular_graph.network.Layout.chain_beads`, the same
    arithmetic on arrays) to ``B``, in the order of ``chains``; returns each chain's first bead."""
    count = np.array([L.n_beads[e] for e in chains], dtype=np.int64)
    per = np.empty((len(chains), 8))  # x0, y0, dx, dy, length, R_u, D, axis index
    kinds, axes = [], []
    for c, (u, v) in enumerate(chains):
        dx, dy = L.vector(u, v)
        x0, y0 = L.pos[u]
        per[c, :7] = x0, y0, dx, dy, math.hypot(dx, dy), L.node_bead[u].radius, L.edge_bead[u, v].diameter
        kinds.append(B.kind(L.edge_bead[u, v]))
        axes.append(_unit(dx, dy))
    edge = np.repeat(np.arange(len(chains)), count)
    offset = np.cumsum(count) - count
    k = np.arange(int(count.sum()), dtype=np.int64) - offset[edge]
    x0, y0, dx, dy, length, ru, d = (per[edge, q] for q in range(7))
    frac = (ru + (k + 0.5) * d) / length  # bead k sits R_u + (k + 1/2) D from u's centre
    pos = np.stack([x0 + frac * dx, y0 + frac * dy], axis=1)
    axis = np.array(axes, dtype=float).reshape(-1, 2)[edge]
    start = B.add_block(pos, np.array(kinds, dtype=np.int64)[edge], axis)
    return start + offset


def _chain_pairs(L, chains, node_bead, chain_start) -> np.ndarray:
    """Neighbour pairs along every chain: ``u``'s bead, the chain's beads, ``v``'s bead, as (m, 2) int64."""
    start, stop = chain_start[:-1], chain_start[1:]
    count = stop - start
    u = np.array([node_bead[e[0]] for e in chains], dtype=np.int64)
    v = np.array([node_bead[e[1]] for e in chains], dtype=np.int64)
    # chain c holds count + 1 pairs: (u, first), (first, first + 1), ..., (last, v); (u, v) when it is empty
    per = count + 1
    c = np.repeat(np.arange(len(chains)), per)
    q = np.arange(int(per.sum()), dtype=np.int64) - np.repeat(np.cumsum(per) - per, per)
    a = np.where(q == 0, u[c], start[c] + q - 1)
    b = np.where(q == count[c], v[c], start[c] + q)
    return np.stack([a, b], axis=1)


def build_model(
    G: nx.DiGraph,
    *,
    mode: str = "3d",
    wall: Material = VEROCLEAR,
    source: str = "striker",
    striker_velocity: float | None = None,
    amplitude: float | None = None,
    exit: str = "free",
    sensor: Material | None = None,
    extension_beads: int = 5,
    contact_gap: float = 0.05,
    corner_backing: bool = True,
    law: ContactLaw = HERTZ,
    wall_damping=None,
) -> DemModel:
    """Compile the scene ``G`` into a :class:`DemModel`.

    Parameters
    ----------
    G : networkx.DiGraph
        A valid scene.
    mode : {"3d", "2d"}
        The seed's v-channel in 3D, or beads confined to the plane by lateral walls.
    wall : Material
        Channel material (default the seed's VeroClear).
    source : {"striker", "inject"}
        A striker bead like the source's chain beads, or an ideal solitary wave
        injected just upstream of each source.
    striker_velocity, amplitude : float, optional
        Override every source's excitation (m/s for a striker, N for an injected
        wave; give at most one).  Otherwise each source's own ``striker_velocity`` /
        ``amplitude`` is used, else the default striker
        (:func:`~granular_graph.excitation.resolve_source` decides, for every
        model alike); a striker runs at the resolved velocity and an injection
        carries the resolved amplitude (each converts exactly into the other).
    exit : {"free", "sensor", "extend"}
        Free end beads, a flat sensor wall at every exit, or ``extension_beads``
        more beads beyond every exit.
    sensor : Material, optional
        Sensor wall material (default the exit bead's own material).
    contact_gap : float
        Pairs starting within this many diameters of touching become contacts.
    corner_backing : bool
        Back every corner bead with a wall on the outside of its bend (default);
        without it the corner bead is held only by its channel.
    law : ContactLaw
        The contact law of every contact (:mod:`granular_graph.contact`): Hertz
        (stiffness from the materials) or Hooke (its ``kn`` / ``kn_wall``),
        elastic or damped.  An injected wave (``source="inject"``) is the Hertz
        chain's solitary wave: it needs a Hertz law.
    wall_damping : Damping or (model, value), optional
        The damping of the channel walls and corner backings (the channel's material), when it
        differs from the beads': ``law``'s damping then acts on the bead contacts and the
        sensors only.  Its model must be ``law``'s (the kernels run one damping model); with an
        elastic ``law`` the walls alone are damped.  Default: the walls are damped as ``law``.

    Examples
    --------
    >>> from granular_graph.topologies import chain
    >>> m = build_model(chain(10))
    >>> m.n_beads, len(m.contact_i), len(m.channel_k), len(m.wall_bead)   # 12 beads + striker
    (13, 12, 13, 0)
    """
    if mode not in MODES:
        raise GranularGraphError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if source not in SOURCES:
        raise GranularGraphError(f"source must be one of {', '.join(SOURCES)}, got {source!r}")
    if exit not in EXITS:
        raise GranularGraphError(f"exit must be one of {', '.join(EXITS)}, got {exit!r}")
    if not isinstance(law, ContactLaw) or law.name not in ("hertz", "hooke"):
        raise DemOptionError(f"law must be a hertz or hooke ContactLaw (granular_graph.contact.hertz / hooke), "
                             f"got {law!r}")
    if source == "inject" and law.name != "hertz":
        raise DemOptionError(f"source='inject' injects the Hertz chain's solitary wave; with the {law.name} law "
                             "use source='striker'")
    checks.integer("", "extension_beads", extension_beads, low=0, error=DemOptionError)
    wall_damping = as_damping(wall_damping)
    if wall_damping is not None and law.damping is not None and wall_damping.model != law.damping.model:
        raise DemOptionError(f"wall_damping must use the law's damping model ({law.damping.model!r}: one model a "
                             f"run), got {wall_damping.model!r}")
    check_excitation("DEM", amplitude=amplitude, striker_velocity=striker_velocity)
    wall = _material("wall", wall)
    sensor = _material("sensor", sensor, optional=True)
    if not isinstance(corner_backing, bool):
        raise DemOptionError(f"corner_backing must be True or False, got {corner_backing!r}")
    checks.finite_number("", "contact_gap", contact_gap, unit="bead diameters", low=0.0, high=1.0,
                         inclusive=(True, False), error=DemOptionError)
    L = validated_layout(G)
    B = _Beads()
    node_bead = {}
    node_xy, node_kind, node_axis = [], [], []
    for q, n in enumerate(L.order):
        ins = [L.vector(p, n) for p in L.pred[n]]
        outs = [L.vector(n, s) for s in L.succ[n]]
        kind = NODE_KINDS[L.kind[n]]
        if kind.bent:  # a bend's bead sits on the bisector of its two chains
            (ti, to) = _unit(*ins[0]), _unit(*outs[0])
            axis = _unit(ti[0] + to[0], ti[1] + to[1])
        elif kind.role == "merge" or not ins:  # along its one outgoing chain (a merge, a source)
            axis = _unit(*outs[0])
        else:  # along its one incoming chain (a fan-out, an exit)
            axis = _unit(*ins[0])
        node_bead[n] = q
        node_xy.append(L.pos[n])
        node_kind.append(B.kind(L.node_bead[n]))
        node_axis.append(axis)
    B.add_block(np.array(node_xy, dtype=float).reshape(-1, 2), np.array(node_kind, dtype=np.int64),
                np.array(node_axis, dtype=float).reshape(-1, 2))
    chains = list(L.n_beads)
    first = _chain_block(B, L, chains)
    chain_start = np.append(first, B.n).astype(np.int64)
    backing = []  # (bead index, unit normal into the bead) of corner backings and sensor walls
    for n in L.order:
        if NODE_KINDS[L.kind[n]].bent and corner_backing:
            ti = _unit(*L.vector(L.pred[n][0], n))
            to = _unit(*L.vector(n, L.succ[n][0]))
            out = _unit(ti[0] - to[0], ti[1] - to[1])  # where the bend pushes its bead
            backing.append((node_bead[n], (-out[0], -out[1]), wall, False))
    topo_pairs = [_chain_pairs(L, chains, node_bead, chain_start)]  # neighbours along every chain
    extra_pairs = []  # and the contacts of the beads added below
    compress = []  # (ghost bead, displacement) applied after the zero-overlap check
    # Sources: a striker bead, or ghost beads holding an injected wave, upstream of the source bead.
    for s in (n for n in L.order if L.kind[n] == "source"):
        (child,) = L.succ[s]
        t = _unit(*L.vector(s, child))
        sb = node_bead[s]
        bead = L.edge_bead[s, child]
        data = G.nodes[s]
        r_s = L.node_bead[s].radius
        exc = resolve_source(bead, data.get("amplitude"), data.get("striker_velocity"), data.get("time", 0.0),
                             amplitude=amplitude, striker_velocity=striker_velocity)
        _check_dem_excitation(s, bead, exc)
        if source == "striker":
            v = exc.striker_velocity
            if exc.impact:
                _check_flight(s, bead, L.node_bead[s], exc, math.hypot(*L.pos[s]))
            # A source's `time` is its impact, after a free flight: the striker starts v * time further back.
            back = r_s + bead.radius + v * exc.impact
            xy = (L.pos[s][0] - t[0] * back, L.pos[s][1] - t[1] * back)
            k = B.add(xy, bead, ("striker", s), t, vel=(v * t[0], v * t[1]))
            extra_pairs.append((k, sb))
        else:
            if exc.impact != 0.0:
                raise SourceError(
                    f"source {s!r} starts at time = {data['time']!r} s; an injected wave starts at t = 0 "
                    "(use source='striker' for delayed sources)"
                )
            overlaps, velocities = _solitary_profile(bead, exc.amplitude)
            # The whole wave sits on ghost beads upstream of the source (ghost 0 touches it and
            # carries the wave's front), so every graph bead starts at rest with zero overlap.
            prev, dist, shift = sb, r_s + bead.radius, 0.0
            for g, vg in enumerate(velocities):
                if g:
                    shift += overlaps[g - 1]
                xy = (L.pos[s][0] - t[0] * dist, L.pos[s][1] - t[1] * dist)
                k = B.add(xy, bead, ("ghost", s, g), t, vel=(vg * t[0], vg * t[1]))
                compress.append((k, (t[0] * shift, t[1] * shift)))
                extra_pairs.append((k, prev))
                prev, dist = k, dist + bead.diameter
    # Exits: sensor walls or extension beads.
    for x in (n for n in L.order if L.kind[n] == "exit"):
        (parent,) = L.pred[x]
        t = _unit(*L.vector(parent, x))
        xb = node_bead[x]
        if exit == "sensor":
            backing.append((xb, (-t[0], -t[1]), sensor or L.node_bead[x].material, True))
        elif exit == "extend":
            bead = L.edge_bead[parent, x]
            prev, dist = xb, L.node_bead[x].radius + bead.radius
            for k in range(extension_beads):
                xy = (L.pos[x][0] + t[0] * dist, L.pos[x][1] + t[1] * dist)
                i = B.add(xy, bead, ("extension", x, k), t)
                extra_pairs.append((prev, i))
                prev, dist = i, dist + bead.diameter
    topo_pairs.append(np.array(extra_pairs, dtype=np.int64).reshape(-1, 2))
    return _assemble(B, mode, wall, np.concatenate(topo_pairs), backing, compress, node_bead,
                     (L.order, chains, chain_start), contact_gap, law, wall_damping,
                     {"mode": mode, "source": source, "exit": exit, "wall": wall.name,
                      "extension_beads": extension_beads if exit == "extend" else 0,
                      "corner_backing": corner_backing,
                      **({"wall_damping": str(wall_damping)} if wall_damping is not None else {})})


def _assemble(B, mode, wall, topo_pairs, backing, compress, node_bead, chains, contact_gap, law, wall_damping,
              settings) -> DemModel:
    pos, vel, kinds, kind, axis = B.arrays()
    n = len(pos)
    beads = BeadKinds(kinds, kind)
    radius = beads.table(lambda b: b.radius)
    mass = beads.table(lambda b: b.mass)
    order, chain_keys, chain_start = chains
    model_labels = BeadLabels(list(order), chain_keys, chain_start, tuple(B.added))
    topo = np.sort(topo_pairs, axis=1)
    r_max = radius.max()
    try:
        near = cKDTree(pos).query_pairs(2.0 * r_max * (1.0 + contact_gap), output_type="ndarray")
    except ValueError:  # coordinates so large that the search's distances overflow
        raise GeometryError(f"bead positions reach {np.abs(pos).max():.3g} m: too far from the origin to "
                            "search for contacts; move the scene near the origin") from None
    near = near.astype(np.int64).reshape(-1, 2)
    ni, nj = near[:, 0], near[:, 1]
    gap = np.sqrt(np.einsum("ij,ij->i", pos[ni] - pos[nj], pos[ni] - pos[nj])) - radius[ni] - radius[nj]
    near = near[gap <= contact_gap * 2.0 * np.minimum(radius[ni], radius[nj])]
    # every pair once, in order (i < j, sorted by i then j): one int64 key a pair
    key = np.unique(np.concatenate([topo[:, 0] * n + topo[:, 1], near[:, 0] * n + near[:, 1]]))
    ci, cj = key // n, key % n
    del key, topo, near, ni, nj, gap
    if n >= _stepper.PARALLEL_BEADS:
        # a scene the stepper runs on threads keeps its contacts grouped by colour (kernels' notes), so
        # that the stepper runs on these arrays instead of a sorted copy of each (about 40 B a bead)
        grouped = colour_order(n, ci, cj)[0]
        ci, cj = ci[grouped], cj[grouped]
    cr = radius[ci] + radius[cj]
    sep = pos[cj] - pos[ci]
    dist = np.linalg.norm(sep, axis=1)
    check_overlaps(pos, radius, model_labels, pairs=np.stack([ci, cj], axis=1))  # validate's rule and message
    # Pairs that touch up to round-off touch exactly: no spurious 1e-18 m overlaps at t = 0.
    touch = np.abs(dist - cr) <= OVERLAP_RTOL * cr
    del sep, dist
    pair_k = np.array([[bead_bead_stiffness(a, b) for b in kinds] for a in kinds], dtype=float).reshape(
        len(kinds), len(kinds))
    ck = pair_k[kind[ci], kind[cj]]
    disp = np.zeros((n, 3))  # calloc'd: only the rows written below take memory
    for i, (dx, dy) in compress:  # an injected wave's ghosts, pre-compressed onto its profile
        disp[i, 0] += dx
        disp[i, 1] += dy
    wb, wn, wk = [], [], []

    def add_wall(i, normal, material):  # a wall touching bead i (zero reference overlap)
        wb.append(i)
        wn.append(normal)
        wk.append(bead_wall_stiffness(beads[i], material))

    # Every bead's channel: the pair of walls along its axis, kept as one entry (its lateral
    # direction), which the kernels evaluate with one projection for both walls.
    channel_lateral = np.empty((n, 2))
    channel_lateral[:, 0] = -axis[:, 1]
    channel_lateral[:, 1] = axis[:, 0]
    del axis
    channel_k = beads.table(lambda b: bead_wall_stiffness(b, wall))
    sensor_wall = np.array([is_sensor for *_, is_sensor in backing], dtype=bool)
    for i, (nx_, ny_), material, _ in backing:
        add_wall(i, (nx_, ny_, 0.0), material)
    wb = np.array(wb, dtype=np.int64)
    wk = np.array(wk, dtype=float)
    if law.name == "hooke":  # one k_n for every contact, as LAMMPS's hooke (walls: kn_wall)
        ck = np.full(len(ck), law.kn)
        kw = law.kn if law.kn_wall is None else law.kn_wall
        wk, channel_k = np.full(len(wk), kw), np.full(len(channel_k), kw)
    if law.damping is None:  # calloc'd zeros: no memory is touched for them
        cg, wg, chg = np.zeros(len(ck)), np.zeros(len(wb)), np.zeros(len(mass))
    else:  # reduced mass and radius of each contact; a wall is infinitely heavy and flat
        cg = law.damping.contact_coefficient(mass[ci] * mass[cj] / (mass[ci] + mass[cj]),
                                             radius[ci] * radius[cj] / (radius[ci] + radius[cj]))
        wg = law.damping.contact_coefficient(mass[wb], radius[wb])
        chg = law.damping.contact_coefficient(mass, radius)
    if wall_damping is not None:  # the channel's own damping; sensors keep the beads'
        cw = wall_damping.contact_coefficient(mass[wb], radius[wb])
        wg = np.where(sensor_wall, wg, cw) if law.damping is not None else np.where(sensor_wall, 0.0, cw)
        chg = wall_damping.contact_coefficient(mass, radius)
        if law.damping is None:  # the walls alone are damped: the kernels run the walls' model
            cg = np.zeros(len(ck))
            law = law.with_damping(wall_damping)
    return DemModel(
        mode=mode,
        pos=pos,
        disp=disp,
        vel=vel,
        mass=mass,
        contact_i=ci,
        contact_j=cj,
        contact_k=ck,
        contact_r=cr,
        contact_touch=touch,
        wall_bead=wb,
        wall_normal=np.array(wn, dtype=float).reshape(-1, 3),
        wall_k=wk,
        wall_overlap=np.zeros(len(wb)),
        lateral=channel_lateral,
        channel_k=channel_k,
        contact_g=np.atleast_1d(np.asarray(cg, dtype=float)),
        wall_g=np.atleast_1d(np.asarray(wg, dtype=float)).reshape(-1),
        channel_g=np.atleast_1d(np.asarray(chg, dtype=float)),
        labels=model_labels,
        beads=beads,
        node_bead=node_bead,
        chain_beads=ChainBeads(chain_keys, chain_start),
        settings=settings,
        law=law,
    )
