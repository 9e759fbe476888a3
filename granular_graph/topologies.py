"""Builders of validated scenes, and scene specifications / files.

Contract
--------
Every builder returns a graph that passed :func:`~granular_graph.network.validate`,
with junction positions (metres) that close exactly:
``|pos[v] - pos[u]| = (n_beads + 1) D``.  Angles are keyword ``alpha_deg`` in
degrees (the only place degrees appear); the graph stores positions only.
Exits carry ``r``, the seed's normalised distance to the middle axis, where a
builder defines one.

:func:`from_spec` builds a scene from a dict shaped like a scene file and
:func:`load_scene` reads one from TOML; both name the offending key on error.

Examples
--------
>>> G = paper_network(2, alpha_deg=35)
>>> sorted(G.nodes[e]["r"] for e in G if G.nodes[e]["kind"] == "exit")
[-0.5, 0.0, 0.5]
>>> G = from_spec({"network": {"builder": "y_split", "alpha_deg": 40.0}})
>>> G.number_of_edges()
3
"""

from __future__ import annotations

import inspect
import math
import numbers
import tomllib
from pathlib import Path
from typing import Any, Callable

import networkx as nx

from .errors import GranularGraphError, SceneError
from .materials import DEFAULT_BEAD, Bead, Material, get_material
from .network import check_excitation, sources, validate

__all__ = [
    "chain",
    "corner",
    "y_split",
    "y_merge",
    "paper_network",
    "BUILDERS",
    "from_spec",
    "load_scene",
]


def _count(name: str, value, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise GranularGraphError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _angle(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (0.0 < value < 90.0):
        raise GranularGraphError(f"{name} must be a number of degrees in (0, 90), got {value!r}")
    return math.radians(float(value))


def _bead(bead) -> Bead:
    if bead is None:
        return DEFAULT_BEAD
    if not isinstance(bead, Bead):
        raise GranularGraphError(f"bead must be a Bead, got {bead!r}")
    return bead


def _new(bead: Bead, name: str) -> nx.DiGraph:
    return nx.DiGraph(bead=bead, name=name)


def _step(pos, n_beads: int, d: float, angle: float) -> tuple[float, float]:
    length = (n_beads + 1) * d
    return pos[0] + length * math.cos(angle), pos[1] + length * math.sin(angle)


def chain(n_beads: int = 20, *, bead: Bead | None = None) -> nx.DiGraph:
    """A straight chain: a source, ``n_beads`` beads, an exit.

    Examples
    --------
    >>> G = chain(10)
    >>> G.nodes["exit"]["pos"]
    (0.1045, 0.0)
    """
    n = _count("n_beads", n_beads)
    b = _bead(bead)
    G = _new(b, f"chain({n})")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    G.add_node("exit", kind="exit", pos=_step((0.0, 0.0), n, b.diameter, 0.0), r=0.0)
    G.add_edge("source", "exit", n_beads=n)
    return validate(G)


def corner(
    alpha_deg: float = 35.0, entry_beads: int = 10, exit_beads: int = 10, *, bead: Bead | None = None
) -> nx.DiGraph:
    """A chain with one bend of ``alpha_deg``: source -> corner -> exit.

    Examples
    --------
    >>> G = corner(30.0)
    >>> [G.nodes[n]["kind"] for n in G]
    ['source', 'corner', 'exit']
    """
    a = _angle("alpha_deg", alpha_deg)
    ne, nx_ = _count("entry_beads", entry_beads), _count("exit_beads", exit_beads)
    b = _bead(bead)
    G = _new(b, f"corner({alpha_deg})")
    c = _step((0.0, 0.0), ne, b.diameter, 0.0)
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    G.add_node("corner", kind="corner", pos=c)
    G.add_node("exit", kind="exit", pos=_step(c, nx_, b.diameter, a))
    G.add_edge("source", "corner", n_beads=ne)
    G.add_edge("corner", "exit", n_beads=nx_)
    return validate(G)


def y_split(
    alpha_deg: float = 35.0, entry_beads: int = 10, branch_beads: int = 10, *, bead: Bead | None = None
) -> nx.DiGraph:
    """A symmetric Y: source -> split -> two exits at +-alpha (r = +-1/2).

    Examples
    --------
    >>> G = y_split(45.0)
    >>> sorted(G.successors("split"))
    ['exit.lower', 'exit.upper']
    """
    a = _angle("alpha_deg", alpha_deg)
    ne, nb = _count("entry_beads", entry_beads), _count("branch_beads", branch_beads)
    b = _bead(bead)
    G = _new(b, f"y_split({alpha_deg})")
    s = _step((0.0, 0.0), ne, b.diameter, 0.0)
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    G.add_node("split", kind="split", pos=s)
    G.add_edge("source", "split", n_beads=ne)
    for name, sign in (("upper", 1.0), ("lower", -1.0)):
        G.add_node(f"exit.{name}", kind="exit", pos=_step(s, nb, b.diameter, sign * a), r=sign * 0.5)
        G.add_edge("split", f"exit.{name}", n_beads=nb)
    return validate(G)


def y_merge(
    alpha_deg: float = 35.0, branch_beads: int = 10, exit_beads: int = 10, *, bead: Bead | None = None
) -> nx.DiGraph:
    """Two synchronised sources whose chains merge at +-alpha into one exit chain.

    Examples
    --------
    >>> G = y_merge(35.0)
    >>> sorted(G.predecessors("merge"))
    ['source.lower', 'source.upper']
    """
    a = _angle("alpha_deg", alpha_deg)
    nb, nx_ = _count("branch_beads", branch_beads), _count("exit_beads", exit_beads)
    b = _bead(bead)
    G = _new(b, f"y_merge({alpha_deg})")
    m = (0.0, 0.0)
    G.add_node("merge", kind="merge", pos=m)
    for name, sign in (("upper", 1.0), ("lower", -1.0)):
        # The source sits back along the branch, so the branch arrives at the merge at -+alpha.
        src = _step(m, nb, b.diameter, math.pi - sign * a)
        G.add_node(f"source.{name}", kind="source", pos=src, time=0.0)
        G.add_edge(f"source.{name}", "merge", n_beads=nb)
    G.add_node("exit", kind="exit", pos=_step(m, nx_, b.diameter, 0.0), r=0.0)
    G.add_edge("merge", "exit", n_beads=nx_)
    return validate(G)


def paper_network(
    levels: int,
    alpha_deg: float = 35.0,
    branch_beads: int = 6,
    entry_beads: int = 10,
    exit_beads: int = 5,
    *,
    link_beads: int | None = None,
    bead: Bead | None = None,
) -> nx.DiGraph:
    """The seed's ordered network of level N (its Fig. 1).

    An entry chain of ``entry_beads`` leads to the first split; every split
    sends two branches of ``branch_beads`` at +-alpha to the lattice nodes of
    the next level; each lattice node is a corner (on the sides) or a merge
    (inside), followed by a straight link of ``link_beads`` (default
    ``branch_beads``) to the next split.  After level N the N+1 lattice nodes
    lead through exit chains of ``exit_beads`` to the exits, at
    r = 1/2 - j/N for j = 0..N (r = 1/2 at the top, y > 0).

    Node ids: ``source``, ``split.K.J`` (K = 0..N-1), ``node.K.J`` (K = 1..N,
    J = 0..K from the top), ``exit.J``.

    Examples
    --------
    >>> G = paper_network(4)
    >>> from collections import Counter
    >>> sorted(Counter(k for _, k in G.nodes(data="kind")).items())
    [('corner', 8), ('exit', 5), ('merge', 6), ('source', 1), ('split', 10)]
    """
    n = _count("levels", levels, 1)
    a = _angle("alpha_deg", alpha_deg)
    nb, ne, nx_ = _count("branch_beads", branch_beads), _count("entry_beads", entry_beads), _count(
        "exit_beads", exit_beads
    )
    nl = nb if link_beads is None else _count("link_beads", link_beads)
    b = _bead(bead)
    d = b.diameter
    G = _new(b, f"paper_network({n}, alpha_deg={alpha_deg}, branch_beads={nb})")
    G.add_node("source", kind="source", pos=(0.0, 0.0))
    x_split = (ne + 1) * d
    G.add_node("split.0.0", kind="split", pos=(x_split, 0.0))
    G.add_edge("source", "split.0.0", n_beads=ne)
    dx, dy = (nb + 1) * d * math.cos(a), (nb + 1) * d * math.sin(a)
    for k in range(1, n + 1):
        x_node = x_split + dx
        for j in range(k + 1):
            node = f"node.{k}.{j}"
            kind = "corner" if j in (0, k) else "merge"
            G.add_node(node, kind=kind, pos=(x_node, (k - 2 * j) * dy))
            for jp in (j - 1, j):  # the splits of the previous level that feed this node
                if 0 <= jp <= k - 1:
                    G.add_edge(f"split.{k - 1}.{jp}", node, n_beads=nb)
            if k < n:
                G.add_node(f"split.{k}.{j}", kind="split", pos=(x_node + (nl + 1) * d, (k - 2 * j) * dy))
                G.add_edge(node, f"split.{k}.{j}", n_beads=nl)
            else:
                G.add_node(
                    f"exit.{j}", kind="exit", pos=(x_node + (nx_ + 1) * d, (k - 2 * j) * dy), r=0.5 - j / n
                )
                G.add_edge(node, f"exit.{j}", n_beads=nx_)
        x_split = x_node + (nl + 1) * d
    return validate(G)


BUILDERS: dict[str, Callable[..., nx.DiGraph]] = {
    f.__name__: f for f in (chain, corner, y_split, y_merge, paper_network)
}
"""Builders a scene file may name under ``[network] builder``."""

_TOP_KEYS = ("network", "nodes", "edges", "bead", "source")
_SOURCE_KEYS = ("amplitude", "striker_velocity", "time")
_NODE_KEYS = ("id", "kind", "pos", "r") + _SOURCE_KEYS
_EDGE_KEYS = ("u", "v", "n_beads", "bead")
_MATERIAL_KEYS = ("name", "density", "youngs_modulus", "poisson_ratio", "source")


def _table(where: str, value) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{where} must be a table, got {value!r}")
    return value


def _unknown(where: str, table: dict, valid) -> None:
    for key in table:
        if key not in valid:
            raise SceneError(f"{where}.{key}: unknown key; valid keys: {', '.join(valid)}")


def _spec_bead(where: str, spec) -> Bead:
    spec = _table(where, spec)
    _unknown(where, spec, ("material", "diameter"))
    mat = spec.get("material", DEFAULT_BEAD.material.name)
    try:
        if isinstance(mat, dict):
            _unknown(f"{where}.material", mat, _MATERIAL_KEYS)
            material = Material(**{"name": "custom", **mat})
        else:
            material = get_material(mat)
        return Bead(material, spec.get("diameter", DEFAULT_BEAD.diameter))
    except (GranularGraphError, TypeError) as exc:
        raise SceneError(f"{where}: {exc}") from None


def _from_builder(spec: dict, bead: Bead | None) -> nx.DiGraph:
    net = _table("network", spec)
    if "builder" not in net:
        raise SceneError(f"network.builder is missing; valid builders: {', '.join(BUILDERS)}")
    name = net["builder"]
    if name not in BUILDERS:
        raise SceneError(f"network.builder = {name!r} is unknown; valid builders: {', '.join(BUILDERS)}")
    builder = BUILDERS[name]
    params = [p for p in inspect.signature(builder).parameters if p != "bead"]
    kwargs = {k: v for k, v in net.items() if k != "builder"}
    for key in kwargs:
        if key not in params:
            raise SceneError(f"network.{key}: not a parameter of {name}; valid: {', '.join(params)}")
    try:
        return builder(**kwargs, bead=bead)
    except TypeError as exc:  # a required parameter is missing
        raise SceneError(f"network ({name}): {exc}") from None


def _from_lists(spec: dict, bead: Bead | None) -> nx.DiGraph:
    G = nx.DiGraph(bead=bead or DEFAULT_BEAD, name=spec.get("name", "scene"))
    nodes = spec.get("nodes")
    if not isinstance(nodes, list) or not nodes:
        raise SceneError("nodes must be a non-empty list of tables ([[nodes]])")
    for i, node in enumerate(nodes):
        where = f"nodes[{i}]"
        node = _table(where, node)
        _unknown(where, node, _NODE_KEYS)
        for key in ("id", "kind", "pos"):
            if key not in node:
                raise SceneError(f"{where}.{key} is missing")
        if node["id"] in G:
            raise SceneError(f"{where}.id = {node['id']!r} is used twice")
        attrs = {k: v for k, v in node.items() if k != "id"}
        if isinstance(attrs["pos"], list):
            attrs["pos"] = tuple(attrs["pos"])
        G.add_node(node["id"], **attrs)
    edges = spec.get("edges")
    if not isinstance(edges, list):
        raise SceneError("edges must be a list of tables ([[edges]])")
    for i, edge in enumerate(edges):
        where = f"edges[{i}]"
        edge = _table(where, edge)
        _unknown(where, edge, _EDGE_KEYS)
        for key in ("u", "v", "n_beads"):
            if key not in edge:
                raise SceneError(f"{where}.{key} is missing")
        for key in ("u", "v"):
            if edge[key] not in G:
                raise SceneError(f"{where}.{key} = {edge[key]!r} is not the id of any node")
        if G.has_edge(edge["u"], edge["v"]):
            raise SceneError(f"{where}: chain {edge['u']!r} -> {edge['v']!r} is given twice")
        attrs = {"n_beads": edge["n_beads"]}
        if "bead" in edge:
            attrs["bead"] = _spec_bead(f"{where}.bead", edge["bead"])
        G.add_edge(edge["u"], edge["v"], **attrs)
    return validate(G)


def from_spec(spec: dict[str, Any]) -> nx.DiGraph:
    """Build a validated scene from a dict shaped like a scene file.

    Parameters
    ----------
    spec : dict
        Either ``network`` (``builder`` plus the builder's keyword arguments)
        or ``nodes`` and ``edges`` lists; optional ``bead`` (``material`` preset
        name or a table of material properties, ``diameter``) and ``source``
        (``striker_velocity`` or ``amplitude``, and ``time``) applied to every
        source that does not set its own.

    Raises
    ------
    SceneError
        Naming the offending key, e.g. ``network.alpha``.

    Examples
    --------
    >>> G = from_spec({"network": {"builder": "chain", "n_beads": 5},
    ...                "source": {"amplitude": 10.0}})
    >>> G.nodes["source"]["amplitude"]
    10.0
    >>> from_spec({"network": {"builder": "chain", "beads": 5}})
    Traceback (most recent call last):
    ...
    granular_graph.errors.SceneError: network.beads: not a parameter of chain; valid: n_beads
    """
    spec = _table("scene", spec)
    _unknown("scene", spec, _TOP_KEYS + ("name",))
    bead = _spec_bead("bead", spec["bead"]) if "bead" in spec else None
    has_net, has_lists = "network" in spec, "nodes" in spec or "edges" in spec
    if has_net == has_lists:
        raise SceneError("a scene needs either a [network] table or [[nodes]] and [[edges]] lists, not both")
    try:
        G = _from_builder(spec["network"], bead) if has_net else _from_lists(spec, bead)
    except SceneError:
        raise
    except GranularGraphError as exc:
        where = "network" if has_net else "scene"
        raise SceneError(f"{where}: {exc}") from None
    if "source" in spec:
        src = _table("source", spec["source"])
        _unknown("source", src, _SOURCE_KEYS)
        try:
            check_excitation("source", **src)
        except GranularGraphError as exc:
            raise SceneError(str(exc)) from None
        for s in sources(G):
            data = G.nodes[s]
            if not any(k in data for k in ("amplitude", "striker_velocity")):
                data.update({k: v for k, v in src.items() if k != "time"})
            if "time" in src and "time" not in data:
                data["time"] = src["time"]
    return G


def load_scene(path: str | Path) -> nx.DiGraph:
    """Read a TOML scene file and return the validated scene.

    Raises
    ------
    SceneError
        If the file is missing or unreadable, is not valid TOML, or has a bad key.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SceneError(f"scene file {str(p)!r}: {exc.strerror or exc}") from None
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene file {str(p)!r} is not valid TOML: {exc}") from None
    try:
        G = from_spec(spec)
    except SceneError as exc:
        raise SceneError(f"scene file {str(p)!r}: {exc}") from None
    G.graph.setdefault("name", p.stem)
    if G.graph.get("name") == "scene":
        G.graph["name"] = p.stem
    return G
