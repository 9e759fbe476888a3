"""Scene files and sweep files: TOML (or dicts shaped like it) to scenes and designs.

Contract
--------
:func:`from_spec` builds a validated scene from a dict shaped like a scene file
and :func:`load_scene` reads one from TOML; both name the offending key on
error.  A ``[network]`` table names any builder of
:data:`~granular_graph.builders.BUILDERS` (re-exported by
:mod:`granular_graph.topologies`) with its keyword arguments under their own names; ``[[nodes]]`` and
``[[edges]]`` list an explicit network.  :func:`load_sweep` reads a sweep file:
a scene (a path or inline), the parameters to ``[vary]`` and an ``[objective]``,
for :func:`~granular_graph.screening.screen`.

Examples
--------
>>> G = from_spec({"network": {"builder": "y_split", "alpha_deg": 40.0}})
>>> G.number_of_edges()
3
"""

from __future__ import annotations

import inspect
import tomllib
from pathlib import Path
from typing import Any

import networkx as nx

from .builders import BUILDERS
from .errors import GranularGraphError, SceneError
from .materials import DEFAULT_BEAD, Bead, Material, get_material
from .network import check_excitation, sources, validate

__all__ = ["from_spec", "load_scene", "load_sweep"]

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


def load_sweep(path: str | Path) -> tuple[dict, dict | list, str]:
    """Read a sweep file (TOML): ``scene`` (a scene file path) or an inline scene, ``[vary]``, ``[objective]``.

    Returns
    -------
    (base spec, vary, objective name)
    """
    # screening imports this module at load time, so its objective table and grid reader are
    # imported when a sweep is read, not here (the sweep format is named by them).
    from .screening import OBJECTIVES, grid_values

    p = Path(path)
    try:
        spec = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SceneError(f"sweep file {str(p)!r}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"sweep file {str(p)!r} is not valid TOML: {exc}") from None
    for key in spec:
        if key not in ("scene", "network", "nodes", "edges", "bead", "source", "vary", "objective", "name"):
            raise SceneError(f"sweep file {str(p)!r}: {key}: unknown key; valid: scene, network, bead, source, "
                             "vary, objective")
    if "vary" not in spec:
        raise SceneError(f"sweep file {str(p)!r}: [vary] is missing")
    obj = spec.get("objective", {"name": "max_exit_amplitude"})
    if not isinstance(obj, dict) or set(obj) - {"name"} or "name" not in obj:
        raise SceneError(f"sweep file {str(p)!r}: [objective] takes name = one of {', '.join(OBJECTIVES)}")
    if obj["name"] not in OBJECTIVES:
        raise SceneError(f"sweep file {str(p)!r}: objective.name = {obj['name']!r} is unknown; valid: "
                         f"{', '.join(OBJECTIVES)}")
    if "scene" in spec:
        scene_path = (p.parent / spec["scene"]) if not Path(spec["scene"]).is_absolute() else Path(spec["scene"])
        try:
            base = tomllib.loads(scene_path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise SceneError(f"sweep file {str(p)!r}: scene = {spec['scene']!r}: {exc.strerror or exc}") from None
    else:
        base = {k: v for k, v in spec.items() if k not in ("vary", "objective", "scene")}
    vary = spec["vary"]
    if not isinstance(vary, dict) or not vary:
        raise SceneError(f"sweep file {str(p)!r}: [vary] must name at least one parameter")
    for name, values in vary.items():
        grid_values(name, values)
    return base, vary, obj["name"]
