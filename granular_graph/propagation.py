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
* **split** (one chain in, k >= 2 out, at any bends and of any beads): every
  pulse goes on down each branch j with its own coefficient T_j
  (:func:`granular_graph.coefficients.log_split_coefficients`); for two
  branches at +-alpha of one bead kind that is the seed's T_S(alpha).
* **corner** (bend alpha): the one-branch split, the seed's T_C(alpha) for one
  bead kind and its mass- and material-corrected form between two beads.
* **merge** (k >= 2 chains in): the pulses of all incoming chains are taken in
  order of arrival.  Pulses from different chains that are equal in amplitude
  (``|log F1 - log F2| <= amplitude_rtol``) and coincide with the first of them
  (``|t1 - t2| <= merge_window`` times its pulse duration) recombine into one
  pulse with the general merge coefficient of those chains
  (:func:`granular_graph.coefficients.log_merge_coefficient`; the seed's
  T_M(alpha) for two at +-alpha of one bead kind), leaving when the last of them
  arrives.  A chain whose quasi-particle would not push the transmitted one
  (:func:`~granular_graph.coefficients.merge_impulses` <= 0) takes no part.  Any
  other pulse goes on as through a corner of its own bend ("corner fallback"):
  with ``leading_only=True`` (default) only the first arrival goes on, otherwise
  the later ones follow it as a trailing train.
  ``Propagation.merges`` records which incoming chains formed every merge's
  leading outgoing pulse (two or more: a recombination).
* The modelling assumptions of the general junctions are stated in
  :mod:`granular_graph.coefficients`; a split one of whose branches would
  receive no impulse raises
  :class:`~granular_graph.errors.UnsupportedJunctionError` naming the node.
* Trailing trains are bounded, and what is dropped is counted in
  ``Propagation.dropped``: two trailing pulses on one chain closer than
  ``merge_window`` pulse durations cannot be told apart and only the larger is
  kept (the earlier one if they agree to round-off; the leading pulse is never coalesced, so it is always the leading
  pass's pulse); a pulse below ``prune_rtol`` times the largest pulse on its
  chain is dropped; at most ``max_pulses`` pulses per chain are kept (the
  leading one and the largest others).  Trailing pulses come only from the
  forward paths of the DAG; reflected pulses and the secondary trains a
  recombination emits are not modelled.
* Amplitudes are carried as natural logs, so nothing underflows (an incident
  1e-300 N pulse through 200 levels stays finite) and mirror paths add the same
  terms in the same order, so they stay exactly equal.

Examples
--------
>>> from granular_graph.topologies import paper_network
>>> res = propagate(paper_network(2, alpha_deg=35), amplitude=48.7)
>>> [(row.node, round(row.amplitude, 4), row.path) for row in res.exits]
[('exit.0', 12.7977, {'S': 2, 'C': 2, 'M': 0}), ('exit.1', 24.3274, {'S': 2, 'C': 1, 'M': 1}), ('exit.2', 12.7977, {'S': 2, 'C': 2, 'M': 0})]
"""

from __future__ import annotations

import itertools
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

_MIRROR_TOL = 1e-12  # rad: bends closer than this are one bend (round-off of the positions)
_TIE_LOG = 1e-12  # log amplitudes this close are a tie between coalescing trailing pulses
_MAX_TABULATED_INPUTS = 6  # merges with more inputs get their recombination subsets on demand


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
    merges : dict
        ``merge node -> tuple of incoming chains (u, node)`` whose leading pulses
        formed the merge's leading outgoing pulse, first arrival first: one chain
        is a corner fallback, two or more a recombination.
    """

    chains: dict
    exits: tuple
    incident: dict
    leading_only: bool
    n_pulses: int
    dropped: dict
    settings: dict = field(default_factory=dict)
    merges: dict = field(default_factory=dict)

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
    bends : dict
        ``junction -> {chain: bend (rad)}``: keyed by every branch of a split
        (signed: the turn from the incoming chain, counter-clockwise positive),
        every incoming chain of a merge and the outgoing chain of a corner (their
        coefficients depend on the magnitude only).  Bends that agree to 1e-12
        rad (round-off of the positions) are given one value.
    """

    graph: nx.DiGraph
    edges: tuple
    log_length: tuple
    log_speed: tuple
    log_width: tuple
    steps: tuple
    bends: dict = field(default_factory=dict)


def compile_scene(G: nx.DiGraph) -> CompiledScene:
    """Validate ``G`` and turn it into a :class:`CompiledScene`.

    Raises
    ------
    GranularGraphError
        From validation, or :class:`~granular_graph.errors.UnsupportedJunctionError`
        naming a split one of whose branches would receive no impulse.

    Examples
    --------
    >>> from granular_graph.topologies import y_split
    >>> scene = compile_scene(y_split(35.0))
    >>> [kind for _, kind, _ in scene.steps]
    ['source', 'split', 'exit', 'exit']
    >>> [round(math.degrees(b), 9) for b in scene.bends["split"].values()]
    [35.0, -35.0]
    """
    return _compile(G, validated_layout(G))


def _signed_bends(L, n) -> dict:
    """Bends (rad) at junction ``n`` of a validated layout; see ``CompiledScene.bends``.

    The magnitudes are the validated ``L.angles`` themselves; a split's branches
    also get the turn's sense, which its coefficients depend on.
    """
    angles = L.angles[n]
    if len(L.succ[n]) < 2:
        return dict(angles) if len(L.pred[n]) != 1 else {(n, L.succ[n][0]): angles[n, L.succ[n][0]]}
    pos = L.pos
    (x0, y0), (x1, y1) = pos[L.pred[n][0]], pos[n]
    rx, ry = x1 - x0, y1 - y0
    bends = {}
    for s in L.succ[n]:
        xb, yb = pos[s]
        bends[n, s] = angles[n, s] if rx * (yb - y1) - ry * (xb - x1) >= 0.0 else -angles[n, s]
    return bends


def _compile(G: nx.DiGraph, L, bends: dict | None = None) -> CompiledScene:
    """Compile a validated layout; ``bends`` (node -> {chain: signed bend}) may replace
    the bends that follow from the positions (the symbolic module's angle sweeps)."""
    edges = tuple(L.n_beads)
    index = {e: i for i, e in enumerate(edges)}
    # Beads by small integer, so that memo keys hash cheaply (a Bead hashes all its fields).
    kinds: list = []
    by_id: dict = {}

    def bead_no(bead):
        k = by_id.get(id(bead))
        if k is None:
            k = next((q for q, other in enumerate(kinds) if other == bead), None)
            if k is None:
                kinds.append(bead)
                k = len(kinds) - 1
            by_id[id(bead)] = k
        return k

    edge_kind = [bead_no(L.edge_bead[e]) for e in edges]
    offsets = [log_wave_speed(b, 0.0) for b in kinds]  # log V = offset + log(F) / 6
    log_speed = tuple(offsets[k] for k in edge_kind)
    log_length = tuple(math.log(L.length(*e)) for e in edges)
    widths = [math.log(pulse_width(b)) for b in kinds]
    log_width = tuple(widths[k] for k in edge_kind)
    memo: dict = {}  # junctions of a lattice share their bends and beads: evaluate each coefficient once

    def beads_of(ks):
        # One bead kind: the mass ratios are 1 and the prefactors cancel, so leave them out.
        return None if all(k == ks[0] for k in ks) else [kinds[k] for k in ks]

    def fallback(bend, k_in, k_out):
        key = ("C", bend, k_in, k_out)
        if key not in memo:
            beads = beads_of((k_in, k_out))
            memo[key] = coef.log_corner_coefficient(bend) if beads is None else \
                coef.log_corner_coefficient(bend, incoming=beads[0], outgoing=beads[1])
        return memo[key]

    canon: dict = {}  # bucket of 1e-11 rad -> the first bend magnitude seen there
    seen: dict = {}  # bend magnitude -> its canonical value

    def canonical(x):
        # Bends that agree to round-off (mirror branches, the same angle at another lattice
        # node) get one value, so mirror paths stay bit-identical and the memo hits.
        m = x if x >= 0.0 else -x
        v = seen.get(m)
        if v is None:
            key = round(m * 1e11)
            for k in (key, key - 1, key + 1):
                v = canon.get(k)
                if v is not None and abs(v - m) <= _MIRROR_TOL:
                    break
            else:
                v = canon[key] = m
            seen[m] = v
        return v if x >= 0.0 else -v

    all_bends = {}
    steps = []
    for n in L.topo:
        kind = L.kind[n]
        ins = [index[p, n] for p in L.pred[n]]
        outs = [index[n, s] for s in L.succ[n]]
        if kind in ("split", "corner", "merge"):
            b = _signed_bends(L, n)
            if bends is not None and n in bends:
                b = {e: bends[n].get(e, v) for e, v in b.items()}
            b = {e: canonical(v) for e, v in b.items()}
            all_bends[n] = b
        if kind == "source":
            data = G.nodes[n]
            payload = (outs[0], data.get("amplitude"), data.get("striker_velocity"),
                       float(data.get("time", 0.0)), L.edge_bead[edges[outs[0]]])
        elif kind == "corner":
            payload = (ins[0], outs[0], fallback(abs(b[edges[outs[0]]]), edge_kind[ins[0]], edge_kind[outs[0]]))
        elif kind == "split":
            branch = [b[edges[o]] for o in outs]
            key = ("S", tuple(branch), edge_kind[ins[0]], tuple(edge_kind[o] for o in outs))
            if key not in memo:
                beads = beads_of((key[2],) + key[3])
                try:
                    memo[key] = coef.log_split_coefficients(branch) if beads is None else \
                        coef.log_split_coefficients(branch, incoming=beads[0], outgoing=beads[1:])
                except UnsupportedJunctionError:
                    try:  # again, to name the branches
                        coef.log_split_coefficients(branch, incoming=kinds[key[2]], outgoing=[kinds[k] for k in key[3]],
                                                    names=[f"branch {n!r} -> {edges[o][1]!r}" for o in outs])
                    except UnsupportedJunctionError as exc:
                        raise UnsupportedJunctionError(f"split {n!r}: {exc}") from None
            payload = (ins[0], tuple(zip(outs, memo[key])))
        elif kind == "merge":
            k_out = edge_kind[outs[0]]
            inputs = tuple((i, fallback(abs(b[edges[i]]), edge_kind[i], k_out), b[edges[i]], edges[i]) for i in ins)
            key = ("T", tuple(abs(x[2]) for x in inputs), tuple(edge_kind[i] for i in ins), k_out)
            if key not in memo:
                beads = beads_of(key[2] + (k_out,))
                memo[key] = _Recombination(key[1], None if beads is None else beads[:-1],
                                           None if beads is None else beads[-1])
            payload = (inputs, outs[0], memo[key])
        else:  # exit
            payload = (ins[0], L.pos[n], G.nodes[n].get("r"))
        steps.append((n, kind, payload))
    return CompiledScene(G, edges, log_length, log_speed, log_width, tuple(steps), all_bends)


class _Recombination(dict):
    """``bit mask of input positions -> (log T, bit mask of those taking part)`` of one merge.

    Filled at compile time for merges of up to ``_MAX_TABULATED_INPUTS`` chains, on
    demand beyond.  Chains whose impulse would be <= 0 are dropped one by one (the
    one with the smallest impulse first) until every remaining chain pushes; with
    fewer than two left the subset does not recombine (log T None, mask 0).
    """

    def __init__(self, bends, beads, bead_out):  # beads None: one bead kind
        super().__init__()
        self._bends, self._beads, self._out = bends, beads, bead_out
        k = len(bends)
        if k <= _MAX_TABULATED_INPUTS:
            for size in range(2, k + 1):
                for subset in itertools.combinations(range(k), size):
                    self[sum(1 << q for q in subset)]

    def __missing__(self, mask):
        active = [q for q in range(len(self._bends)) if mask >> q & 1]
        while len(active) >= 2:
            bends = [self._bends[k] for k in active]
            beads = None if self._beads is None else [self._beads[k] for k in active]
            try:
                lt = coef.log_merge_coefficient(bends, incoming=beads, outgoing=self._out)
            except UnsupportedJunctionError:
                if beads is None:
                    impulses = coef.merge_impulses(bends)
                else:
                    a = [math.exp(coef.log_prefactor(bd) - coef.log_prefactor(beads[0])) for bd in beads]
                    impulses = coef.merge_impulses(bends, [bd.mass / self._out.mass for bd in beads], a)
                del active[min(range(len(active)), key=lambda q: impulses[q])]
                continue
            self[mask] = (lt, sum(1 << q for q in active))
            return self[mask]
        self[mask] = (None, 0)
        return self[mask]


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
    merges: dict = {}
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
                # Equal pulses reached by different paths differ by round-off; keeping the earlier
                # one unless the later is larger beyond it makes the choice scale-invariant.
                if p[0] > q[0] + _TIE_LOG:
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
            i, outs = payload
            arrived = arrive(i)
            for o, lt in outs:
                depart(o, [(lf + lt, t1, (w[0] + 1, w[1], w[2])) for lf, _, t1, w in arrived])
        elif kind == "merge":
            inputs, o, table = payload
            out, parts = _merge(inputs, table, arrive, log_width, log_speed, amplitude_rtol, merge_window)
            # The first output leads unless a later one leaves earlier (a recombination waits for its last pulse).
            merges[n] = parts[0] if len(out) == 1 else parts[
                min(range(len(out)), key=lambda q: (out[q][1], -out[q][0], out[q][2]))]
            depart(o, out)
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
        merges=merges,
    )


def _event_order(ev):
    return ev[0], -ev[1], ev[2]


def _merge(inputs, table, arrive, log_width, log_speed, amplitude_rtol, merge_window):
    """Outgoing pulses of a merge, and for each the incoming chains it came from (first arrival first).

    Equal coincident pulses of different chains recombine with their chains'
    coefficient; every other pulse passes as through a corner of its own bend.
    """
    events = []  # (t_arrival, logF, word, input position)
    for k, inp in enumerate(inputs):
        events.extend((t1, lf, w, k) for lf, _, t1, w in arrive(inp[0]))
    events.sort(key=_event_order)
    used = [False] * len(events)
    out, parts = [], []
    for a, (ta, lfa, wa, ka) in enumerate(events):
        if used[a]:
            continue
        used[a] = True
        i = inputs[ka][0]
        window = merge_window * math.exp(log_width[i] - log_speed[i] - lfa / 6.0)
        group = [a]  # the first matching event of each other chain, in order of arrival
        mask = 1 << ka
        for b in range(a + 1, len(events)):
            tb, lfb, _, kb = events[b]
            if tb - ta > window:
                break
            if not used[b] and not mask >> kb & 1 and abs(lfb - lfa) <= amplitude_rtol:
                group.append(b)
                mask |= 1 << kb
        if len(group) > 1:
            lt, active = table[mask]
            if active >> ka & 1:
                t_out = ta
                chains = []
                for b in group:
                    if active >> events[b][3] & 1:
                        used[b] = True
                        t_out = events[b][0]  # in order of arrival: the last is the latest
                        chains.append(inputs[events[b][3]][3])
                out.append((lfa + lt, t_out, (wa[0], wa[1], wa[2] + 1)))
                parts.append(tuple(chains))
                continue
        out.append((lfa + inputs[ka][1], ta, (wa[0], wa[1] + 1, wa[2])))
        parts.append((inputs[ka][3],))
    return out, parts
