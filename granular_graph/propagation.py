r"""The analytic quasi-particle pass over a scene.

Contract
--------
:func:`propagate` walks the DAG in topological order and carries pulses
(log amplitude, times) along every chain; it returns a frozen
:class:`Propagation` with per-chain pulses and an exits table.

Physics
-------
* A pulse of particle force F crosses a chain of centre-to-centre length L in
  ``L / V(F)``, with V the solitary-wave speed of the chain's beads
  (:func:`granular_graph.solitary.log_wave_speed`, V ~ F^(1/6)).  Times are
  those at which the pulse's peak passes the junction beads' centres; t = 0 (or
  the source's ``time``) is the pulse leaving the source bead.
* **split** (two branches at +-alpha): every pulse goes on down each branch
  with T_S(alpha).
* **corner** (bend alpha): T_C(alpha).
* **merge**: the pulses of all incoming chains are taken in order of arrival.
  Two that come from different chains with equal bends, are equal in amplitude
  (``|log F1 - log F2| <= amplitude_rtol``) and coincide
  (``|t1 - t2| <= merge_window`` times the pulse duration) recombine into one
  pulse with T_M(alpha), leaving when the later one arrives.  Any other pulse
  goes on as through a corner of its own bend, T_C ("corner fallback"): with
  ``leading_only=True`` (default) only the first arrival goes on, otherwise the
  later ones follow it as a trailing train.
* Trailing trains are bounded, and what is dropped is counted in
  ``Propagation.dropped``: two trailing pulses on one chain closer than
  ``merge_window`` pulse durations cannot be told apart and only the larger is
  kept (the leading pulse is never coalesced, so it is always the leading
  pass's pulse); a pulse below ``prune_rtol`` times the largest pulse on its
  chain is dropped; at most ``max_pulses`` pulses per chain are kept (the
  leading one and the largest others).  Trailing pulses come only from the
  forward paths of the DAG; reflected pulses and the secondary trains a
  recombination emits are not modelled.
* Amplitudes are carried as natural logs, so nothing underflows (an incident
  1e-300 N pulse through 200 levels stays finite) and mirror paths add the same
  terms in the same order, so they stay exactly equal.

The seed's coefficients cover symmetric two-way splits and merges of one bead
kind; other junctions raise :class:`~granular_graph.errors.UnsupportedJunctionError`
naming the node.

Examples
--------
>>> from granular_graph.topologies import paper_network
>>> res = propagate(paper_network(2, alpha_deg=35), amplitude=48.7)
>>> [(row.node, round(row.amplitude, 4), row.path) for row in res.exits]
[('exit.0', 12.7977, {'S': 2, 'C': 2, 'M': 0}), ('exit.1', 24.3274, {'S': 2, 'C': 1, 'M': 1}), ('exit.2', 12.7977, {'S': 2, 'C': 2, 'M': 0})]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx

from . import coefficients as coef
from .errors import GranularGraphError, UnsupportedJunctionError
from .network import check_excitation, validated_layout
from .solitary import log_wave_speed, pulse_width, striker_amplitude

__all__ = ["Pulse", "ExitRow", "Propagation", "CompiledScene", "compile_scene", "propagate", "DEFAULT_STRIKER_VELOCITY"]

DEFAULT_STRIKER_VELOCITY = 0.44
"""m/s, the seed's striker, used when neither the call nor the source sets an excitation."""

_ANGLE_TOL = 1e-9  # rad: bends this close count as equal (a symmetric junction)


@dataclass(frozen=True)
class Pulse:
    """One pulse on one chain.

    Attributes
    ----------
    log_amplitude : float
        Natural log of the particle force (N) on the chain.
    t_start, t_end : float
        Times (s) its peak passes the chain's first and last junction beads.
    word : tuple of int
        Counts of splits, corners (incl. corner fallbacks) and recombinations on its path.
    """

    log_amplitude: float
    t_start: float
    t_end: float
    word: tuple[int, int, int]

    @property
    def amplitude(self) -> float:
        """Particle force in N (0.0 if it underflows; ``log_amplitude`` stays exact)."""
        return math.exp(self.log_amplitude)


@dataclass(frozen=True)
class ExitRow:
    """The leading pulse at one exit."""

    node: object
    pos: tuple[float, float]
    r: float | None
    amplitude: float
    log_amplitude: float
    time: float
    path: dict[str, int]

    def to_dict(self) -> dict:
        """JSON-ready dict; the node id printed as a string."""
        return {
            "node": str(self.node),
            "pos": list(self.pos),
            "r": self.r,
            "amplitude": self.amplitude,
            "log_amplitude": self.log_amplitude,
            "time": self.time,
            "path": dict(self.path),
        }


@dataclass(frozen=True)
class Propagation:
    """Result of :func:`propagate`.

    Attributes
    ----------
    chains : dict
        ``(u, v) -> tuple[Pulse, ...]`` in order of arrival (the leading pulse first).
    exits : tuple of ExitRow
        The leading pulse at every exit, in the graph's node order.
    incident : dict
        ``source -> (amplitude N, time s)``.
    leading_only : bool
    n_pulses : int
        Pulses carried over all chains.
    dropped : dict
        Trailing pulses not carried: ``below_prune_rtol``, ``coalesced`` (closer
        than ``merge_window`` to a larger trailing pulse on the same chain) and
        ``over_max_pulses``.
    settings : dict
        The tolerances used.
    """

    chains: dict
    exits: tuple
    incident: dict
    leading_only: bool
    n_pulses: int
    dropped: dict
    settings: dict = field(default_factory=dict)

    def exit(self, node) -> ExitRow:
        """The row of exit ``node``."""
        for row in self.exits:
            if row.node == node:
                return row
        raise KeyError(f"{node!r} is not an exit of this scene")

    def leading(self, u, v) -> Pulse:
        """The leading pulse on chain ``u -> v``."""
        return self.chains[u, v][0]

    def to_dict(self) -> dict:
        """JSON-ready summary: exits, incident pulses, counts and settings."""
        return {
            "exits": [row.to_dict() for row in self.exits],
            "incident": {str(s): {"amplitude": a, "time": t} for s, (a, t) in self.incident.items()},
            "leading_only": self.leading_only,
            "n_pulses": self.n_pulses,
            "dropped": dict(self.dropped),
            "settings": dict(self.settings),
        }


@dataclass(frozen=True)
class CompiledScene:
    """A validated scene as flat lists, for repeated analytic passes.

    Build it with :func:`compile_scene`; :func:`propagate` accepts it in place
    of the graph and then skips validation and geometry.

    Attributes
    ----------
    graph : networkx.DiGraph
        The scene it was compiled from (for node ids and positions).
    edges : tuple
        ``(u, v)`` of chain i.
    log_length, log_speed, log_width : tuple of float
        Per chain: log of its junction distance (m), the offset c_i in
        log V = c_i + log(F)/6 of its beads, and log of its pulse width (m).
    steps : tuple
        One entry per node in topological order: ``(node, kind, payload)``.
    """

    graph: nx.DiGraph
    edges: tuple
    log_length: tuple
    log_speed: tuple
    log_width: tuple
    steps: tuple


def compile_scene(G: nx.DiGraph) -> CompiledScene:
    """Validate ``G`` and turn it into a :class:`CompiledScene`.

    Raises
    ------
    GranularGraphError
        From validation, or :class:`~granular_graph.errors.UnsupportedJunctionError`
        naming a junction the seed's coefficients do not cover.

    Examples
    --------
    >>> from granular_graph.topologies import y_split
    >>> scene = compile_scene(y_split(35.0))
    >>> [kind for _, kind, _ in scene.steps]
    ['source', 'split', 'exit', 'exit']
    """
    L = validated_layout(G)
    edges = tuple(L.n_beads)
    index = {e: i for i, e in enumerate(edges)}
    offsets: dict = {}
    log_speed = []
    for e in edges:
        bead = L.edge_bead[e]
        if bead not in offsets:
            offsets[bead] = log_wave_speed(bead, 0.0)  # log V = offset + log(F) / 6
        log_speed.append(offsets[bead])
    log_length = tuple(math.log(L.length(*e)) for e in edges)
    log_width = tuple(math.log(pulse_width(L.edge_bead[e])) for e in edges)
    memo: dict = {}

    def log_t(fn, angle):
        # Junctions of a lattice share their angles; evaluate each coefficient once.
        key = (fn, angle)
        if key not in memo:
            memo[key] = fn(angle)
        return memo[key]

    steps = []
    for n in L.topo:
        kind = L.kind[n]
        ins = [index[p, n] for p in L.pred[n]]
        outs = [index[n, s] for s in L.succ[n]]
        if kind in ("split", "corner", "merge"):
            bead = L.node_bead[n]
            if any(L.edge_bead[edges[i]] is not bead and L.edge_bead[edges[i]] != bead for i in ins + outs):
                raise UnsupportedJunctionError(
                    f"{kind} {n!r} joins chains of different beads; the seed's coefficients "
                    "assume one bead kind at a junction (give its chains and junction bead one bead)"
                )
        angles = L.angles[n]
        if kind == "source":
            data = G.nodes[n]
            payload = (outs[0], data.get("amplitude"), data.get("striker_velocity"),
                       float(data.get("time", 0.0)), L.edge_bead[edges[outs[0]]])
        elif kind == "corner":
            payload = (ins[0], outs[0], log_t(coef.log_corner, angles[edges[outs[0]]]))
        elif kind == "split":
            branch = [angles[edges[i]] for i in outs]
            if len(outs) != 2 or abs(branch[0] - branch[1]) > _ANGLE_TOL:
                desc = ", ".join(f"{math.degrees(b):.6g}" for b in branch)
                raise UnsupportedJunctionError(
                    f"split {n!r} has {len(outs)} branches at {desc} degrees; the seed's T_S covers "
                    "two branches at equal and opposite angles"
                )
            payload = (ins[0], tuple(outs), log_t(coef.log_split, branch[0]))
        elif kind == "merge":
            payload = (tuple((i, log_t(coef.log_corner, angles[edges[i]]), angles[edges[i]]) for i in ins), outs[0])
        else:  # exit
            payload = (ins[0], L.pos[n], G.nodes[n].get("r"))
        steps.append((n, kind, payload))
    return CompiledScene(G, edges, log_length, tuple(log_speed), log_width, tuple(steps))


def propagate(
    G: nx.DiGraph | CompiledScene,
    *,
    amplitude: float | None = None,
    striker_velocity: float | None = None,
    leading_only: bool = True,
    amplitude_rtol: float = 1e-6,
    merge_window: float = 0.1,
    prune_rtol: float = 1e-3,
    max_pulses: int = 64,
) -> Propagation:
    """Carry pulses through a scene (see the module docstring for the physics).

    Parameters
    ----------
    G : networkx.DiGraph or CompiledScene
        A scene (:mod:`granular_graph.network`); a graph is validated and
        compiled first, a :class:`CompiledScene` is used as it is.
    amplitude : float, optional
        Incident particle force (N) at every source; overrides the sources' own.
    striker_velocity : float, optional
        Striker velocity (m/s) at every source, converted with
        :func:`~granular_graph.solitary.striker_amplitude`.  Without either, each
        source's ``amplitude`` / ``striker_velocity`` is used, else 0.44 m/s.
    leading_only : bool
        Carry only the leading pulse of every chain (default), or trailing trains too.
    amplitude_rtol : float
        Two pulses at a merge are equal when their logs differ by at most this
        (a relative amplitude tolerance).
    merge_window : float
        Pulses closer in time than this fraction of the pulse duration coincide:
        at a merge they may recombine; on one chain only the larger is kept.
    prune_rtol : float
        Trailing pulses below this fraction of their chain's largest pulse are dropped.
    max_pulses : int
        At most this many pulses per chain (the leading one and the largest others).

    Returns
    -------
    Propagation
    """
    scene = G if isinstance(G, CompiledScene) else compile_scene(G)
    check_excitation("propagate", amplitude=amplitude, striker_velocity=striker_velocity)
    for name, value in (("amplitude_rtol", amplitude_rtol), ("merge_window", merge_window),
                        ("prune_rtol", prune_rtol)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0 <= value < math.inf):
            raise GranularGraphError(f"propagate: {name} must be a finite number >= 0, got {value!r}")
    if isinstance(max_pulses, bool) or not isinstance(max_pulses, int) or max_pulses < 1:
        raise GranularGraphError(f"propagate: max_pulses must be an integer >= 1, got {max_pulses!r}")
    log_prune = math.log(prune_rtol) if prune_rtol > 0 else -math.inf
    log_len, log_speed, log_width = scene.log_length, scene.log_speed, scene.log_width
    departing: list = [None] * len(scene.edges)  # per chain: [(logF, t_start, word)] by time
    carried: list = [None] * len(scene.edges)
    dropped = {"below_prune_rtol": 0, "coalesced": 0, "over_max_pulses": 0}
    exit_rows = []
    incident = {}

    def arrive(i):
        lf_t = log_len[i] - log_speed[i]
        out = [(lf, t0, t0 + math.exp(lf_t - lf / 6.0), w) for lf, t0, w in departing[i]]
        carried[i] = out
        return out

    def depart(i, pulses):
        # A total order (time, then size, then path) so that mirror-image chains,
        # which carry identical pulses in another input order, stay identical.
        pulses.sort(key=lambda p: (p[1], -p[0], p[2]))
        if leading_only or len(pulses) == 1:
            departing[i] = pulses[:1]
            return
        width = log_width[i] - log_speed[i]
        kept = [pulses[0]]
        for p in pulses[1:]:
            q = kept[-1]
            # The leading pulse is never coalesced, so it is the leading pass's pulse.
            if len(kept) > 1 and p[1] - q[1] <= merge_window * math.exp(width - max(p[0], q[0]) / 6.0):
                dropped["coalesced"] += 1
                if p[0] > q[0]:
                    kept[-1] = p
            else:
                kept.append(p)
        floor = max(p[0] for p in kept) + log_prune
        pulses = [p for p in kept if p[0] >= floor]
        dropped["below_prune_rtol"] += len(kept) - len(pulses)
        if len(pulses) > max_pulses:
            dropped["over_max_pulses"] += len(pulses) - max_pulses
            rest = sorted(pulses[1:], key=lambda p: (-p[0], p[1], p[2]))[: max_pulses - 1]
            pulses = [pulses[0]] + sorted(rest, key=lambda p: (p[1], -p[0], p[2]))
        departing[i] = pulses

    for n, kind, payload in scene.steps:
        if kind == "source":
            i, own_amp, own_v, t0, bead = payload
            if amplitude is not None or striker_velocity is not None:
                own_amp, own_v = amplitude, striker_velocity
            if own_amp is not None:
                f = float(own_amp)
            else:
                f = striker_amplitude(bead, DEFAULT_STRIKER_VELOCITY if own_v is None else own_v)
            incident[n] = (f, t0)
            departing[i] = [(math.log(f), t0, (0, 0, 0))]
        elif kind == "corner":
            i, o, lt = payload
            depart(o, [(lf + lt, t1, (w[0], w[1] + 1, w[2])) for lf, _, t1, w in arrive(i)])
        elif kind == "split":
            i, outs, lt = payload
            arrived = arrive(i)
            for o in outs:
                depart(o, [(lf + lt, t1, (w[0] + 1, w[1], w[2])) for lf, _, t1, w in arrived])
        elif kind == "merge":
            depart(payload[1], _merge(n, payload[0], arrive, log_width, log_speed,
                                      amplitude_rtol, merge_window))
        else:
            i, pos, r = payload
            lf, _, t1, w = arrive(i)[0]
            exit_rows.append(ExitRow(n, pos, r, math.exp(lf), lf, t1, {"S": w[0], "C": w[1], "M": w[2]}))
    order = {n: k for k, n in enumerate(scene.graph)}
    exit_rows.sort(key=lambda row: order[row.node])
    chains = {e: tuple(Pulse(*p) for p in carried[i]) for i, e in enumerate(scene.edges)}
    return Propagation(
        chains=chains,
        exits=tuple(exit_rows),
        incident=incident,
        leading_only=leading_only,
        n_pulses=sum(len(p) for p in carried),
        dropped=dropped,
        settings={"amplitude_rtol": amplitude_rtol, "merge_window": merge_window,
                  "prune_rtol": prune_rtol, "max_pulses": max_pulses},
    )


def _merge(n, inputs, arrive, log_width, log_speed, amplitude_rtol, merge_window):
    """Outgoing pulses of merge ``n``: equal coincident pairs recombine (T_M), the rest pass (T_C)."""
    events = []  # (t_arrival, logF, word, input position)
    for k, (i, _, _) in enumerate(inputs):
        events.extend((t1, lf, w, k) for lf, _, t1, w in arrive(i))
    events.sort(key=lambda ev: (ev[0], -ev[1], ev[2]))
    used = [False] * len(events)
    out = []
    for a, (ta, lfa, wa, ka) in enumerate(events):
        if used[a]:
            continue
        used[a] = True
        i = inputs[ka][0]
        window = merge_window * math.exp(log_width[i] - log_speed[i] - lfa / 6.0)
        partners = []
        for b in range(a + 1, len(events)):
            tb, lfb, _, kb = events[b]
            if tb - ta > window:
                break
            if not used[b] and kb != ka and abs(lfb - lfa) <= amplitude_rtol:
                partners.append(b)
        if not partners:
            out.append((lfa + inputs[ka][1], ta, (wa[0], wa[1] + 1, wa[2])))
            continue
        b = partners[0]
        kb = events[b][3]
        alpha_a, alpha_b = inputs[ka][2], inputs[kb][2]
        n_chains = 1 + len({events[p][3] for p in partners})
        if n_chains > 2 or abs(alpha_a - alpha_b) > _ANGLE_TOL:
            raise UnsupportedJunctionError(
                f"merge {n!r}: equal pulses arrive together from {n_chains} chains at bends "
                f"{math.degrees(alpha_a):.6g} and {math.degrees(alpha_b):.6g} degrees; the seed's "
                "T_M covers two equal pulses at equal and opposite bends"
            )
        used[b] = True
        out.append((lfa + coef.log_recombine(alpha_a), events[b][0], (wa[0], wa[1], wa[2] + 1)))
    return out
