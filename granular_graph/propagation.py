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
* Trailing trains are pruned: a pulse below ``prune_rtol`` times the largest
  pulse on its chain is dropped (and counted).  Trailing pulses come only from
  the forward paths of the DAG; reflected pulses and the secondary trains a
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
from .network import chain_length, check_excitation, edge_bead, junction_angles, node_bead, node_pos
from .network import validate as validate_graph
from .solitary import WIDTH_DIAMETERS, _log_speed_offset, striker_amplitude

__all__ = ["Pulse", "ExitRow", "Propagation", "propagate", "DEFAULT_STRIKER_VELOCITY"]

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
    n_pruned : int
        Trailing pulses dropped below ``prune_rtol``.
    settings : dict
        The tolerances used.
    """

    chains: dict
    exits: tuple
    incident: dict
    leading_only: bool
    n_pulses: int
    n_pruned: int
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
            "n_pruned": self.n_pruned,
            "settings": dict(self.settings),
        }


def _junction_plan(G: nx.DiGraph, n, kind: str):
    """(kind, coefficient data) of node n, refusing what the seed's coefficients don't cover."""
    beads = {node_bead(G, n)} | {edge_bead(G, *e) for e in G.in_edges(n)} | {
        edge_bead(G, *e) for e in G.out_edges(n)
    }
    if len(beads) > 1 and kind in ("split", "corner", "merge"):
        raise UnsupportedJunctionError(
            f"{kind} {n!r} joins chains of different beads; the seed's coefficients assume one "
            "bead kind at a junction (give its chains and junction bead the same bead)"
        )
    angles = junction_angles(G, n)
    if kind == "corner":
        (e_out,) = G.out_edges(n)
        return coef.log_corner(angles[e_out])
    if kind == "split":
        outs = list(G.out_edges(n))
        if len(outs) != 2 or abs(angles[outs[0]] - angles[outs[1]]) > _ANGLE_TOL:
            desc = ", ".join(f"{math.degrees(angles[e]):.6g}" for e in outs)
            raise UnsupportedJunctionError(
                f"split {n!r} has {len(outs)} branches at {desc} degrees; the seed's T_S covers "
                "two branches at equal and opposite angles"
            )
        return coef.log_split(angles[outs[0]])
    if kind == "merge":
        ins = list(G.in_edges(n))
        return [(e, coef.log_corner(angles[e]), angles[e]) for e in ins]
    return None


def _excitation(G, s, amplitude, striker_velocity):
    data = G.nodes[s]
    (e,) = G.out_edges(s)
    bead = edge_bead(G, *e)
    t0 = float(data.get("time", 0.0))
    if amplitude is not None:
        return math.log(amplitude), t0
    if striker_velocity is not None:
        return math.log(striker_amplitude(bead, striker_velocity)), t0
    if "amplitude" in data:
        return math.log(data["amplitude"]), t0
    v = data.get("striker_velocity", DEFAULT_STRIKER_VELOCITY)
    return math.log(striker_amplitude(bead, v)), t0


def propagate(
    G: nx.DiGraph,
    *,
    amplitude: float | None = None,
    striker_velocity: float | None = None,
    leading_only: bool = True,
    amplitude_rtol: float = 1e-6,
    merge_window: float = 0.1,
    prune_rtol: float = 1e-3,
    validate: bool = True,
) -> Propagation:
    """Carry pulses through the scene ``G`` (see the module docstring for the physics).

    Parameters
    ----------
    G : networkx.DiGraph
        A scene (:mod:`granular_graph.network`).
    amplitude : float, optional
        Incident particle force (N) at every source; overrides the sources' own.
    striker_velocity : float, optional
        Striker velocity (m/s) at every source, converted with
        :func:`~granular_graph.solitary.striker_amplitude`.  Without either, each
        source's ``amplitude`` / ``striker_velocity`` is used, else 0.44 m/s.
    leading_only : bool
        Carry only the leading pulse of every chain (default), or trailing trains too.
    amplitude_rtol : float
        Relative amplitude tolerance for two pulses to count as equal at a merge.
    merge_window : float
        Largest arrival-time difference for recombination, as a fraction of the pulse duration.
    prune_rtol : float
        Trailing pulses below this fraction of their chain's largest pulse are dropped.
    validate : bool
        Validate ``G`` first (default).  Pass False only for a graph already validated.

    Returns
    -------
    Propagation
    """
    if validate:
        validate_graph(G)
    check_excitation("propagate", amplitude=amplitude, striker_velocity=striker_velocity)
    for name, value in (("amplitude_rtol", amplitude_rtol), ("merge_window", merge_window), ("prune_rtol", prune_rtol)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise GranularGraphError(f"propagate: {name} must be a finite number >= 0, got {value!r}")
    log_prune = math.log(prune_rtol) if prune_rtol > 0 else -math.inf
    # Per chain: log of its length, the log-speed offset of its beads, and the log pulse width.
    geo = {}
    for u, v in G.edges:
        bead = edge_bead(G, u, v)
        geo[u, v] = (math.log(chain_length(G, u, v)), _log_speed_offset(bead), math.log(WIDTH_DIAMETERS * bead.diameter))
    departing: dict[tuple, list] = {}  # chain -> [(logF, t_start, word)] sorted by time
    chains: dict[tuple, tuple] = {}
    exit_rows = []
    incident = {}
    n_pruned = 0

    def arrive(e):
        log_len, off, _ = geo[e]
        out = [(lf, t0, t0 + math.exp(log_len - off - lf / 6.0), w) for lf, t0, w in departing.pop(e)]
        chains[e] = tuple(Pulse(lf, t0, t1, w) for lf, t0, t1, w in out)
        return out

    def depart(e, pulses):
        nonlocal n_pruned
        pulses.sort(key=lambda p: p[1])
        if leading_only:
            pulses = pulses[:1]
        elif len(pulses) > 1:
            floor = max(p[0] for p in pulses) + log_prune
            kept = [p for p in pulses if p[0] >= floor]
            n_pruned += len(pulses) - len(kept)
            pulses = kept
        departing[e] = pulses

    for n in nx.topological_sort(G):
        kind = G.nodes[n]["kind"]
        plan = _junction_plan(G, n, kind)
        if kind == "source":
            lf, t0 = _excitation(G, n, amplitude, striker_velocity)
            incident[n] = (math.exp(lf), t0)
            (e,) = G.out_edges(n)
            depart(e, [(lf, t0, (0, 0, 0))])
            continue
        if kind == "merge":
            _merge(G, n, plan, arrive, depart, geo, amplitude_rtol, merge_window)
            continue
        (e_in,) = G.in_edges(n)
        arrived = arrive(e_in)
        if kind == "exit":
            lf, _, t1, w = arrived[0]
            data = G.nodes[n]
            exit_rows.append(
                ExitRow(n, node_pos(G, n), data.get("r"), math.exp(lf), lf, t1, dict(zip("SCM", w)))
            )
            continue
        for e in G.out_edges(n):
            if kind == "split":
                depart(e, [(lf + plan, t1, (w[0] + 1, w[1], w[2])) for lf, _, t1, w in arrived])
            else:  # corner
                depart(e, [(lf + plan, t1, (w[0], w[1] + 1, w[2])) for lf, _, t1, w in arrived])
    order = {n: i for i, n in enumerate(G.nodes)}
    exit_rows.sort(key=lambda row: order[row.node])
    chains = {e: chains[e] for e in G.edges}
    return Propagation(
        chains=chains,
        exits=tuple(exit_rows),
        incident=incident,
        leading_only=leading_only,
        n_pulses=sum(len(p) for p in chains.values()),
        n_pruned=n_pruned,
        settings={"amplitude_rtol": amplitude_rtol, "merge_window": merge_window, "prune_rtol": prune_rtol},
    )


def _merge(G, n, plan, arrive, depart, geo, amplitude_rtol, merge_window):
    """Recombine equal coincident pulses with T_M, pass the others with T_C of their bend."""
    events = []  # (t_arrival, logF, word, input index)
    for i, (e, _, _) in enumerate(plan):
        events.extend((t1, lf, w, i) for lf, _, t1, w in arrive(e))
    events.sort(key=lambda ev: ev[0])
    (e_out,) = G.out_edges(n)
    used = [False] * len(events)
    out = []
    for a, (ta, lfa, wa, ia) in enumerate(events):
        if used[a]:
            continue
        used[a] = True
        # The pulse duration (width / speed) of this pulse on its own chain sets the window.
        log_len, off, log_width = geo[plan[ia][0]]
        window = merge_window * math.exp(log_width - off - lfa / 6.0)
        partners = [
            b
            for b in range(a + 1, len(events))
            if not used[b]
            and events[b][3] != ia
            and events[b][0] - ta <= window
            and abs(events[b][1] - lfa) <= amplitude_rtol
        ]
        if not partners:
            out.append((lfa + plan[ia][1], ta, (wa[0], wa[1] + 1, wa[2])))
            continue
        b = partners[0]
        ib = events[b][3]
        alpha_a, alpha_b = plan[ia][2], plan[ib][2]
        if len({events[p][3] for p in partners}) > 1 or abs(alpha_a - alpha_b) > _ANGLE_TOL:
            raise UnsupportedJunctionError(
                f"merge {n!r}: equal pulses arrive together from "
                f"{1 + len({events[p][3] for p in partners})} chains at bends "
                f"{math.degrees(alpha_a):.6g} and {math.degrees(alpha_b):.6g} degrees; the seed's "
                "T_M covers two equal pulses at equal and opposite bends"
            )
        used[b] = True
        out.append((lfa + coef.log_recombine(alpha_a), events[b][0], (wa[0], wa[1], wa[2] + 1)))
    depart(e_out, out)
