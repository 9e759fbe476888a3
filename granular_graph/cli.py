"""The ``granular-graph`` command.

Contract
--------
``granular-graph predict SCENE.toml [--json] [--plot FILE.png] [--trailing]
[--amplitude F | --striker-velocity V]`` prints the exits table of the analytic
pass; ``granular-graph demo [--json]`` does the same for the seed's paper
network, N = 4, alpha = 35 degrees.  With ``--json`` one JSON object goes to
stdout.  Every user error (unknown option, bad file, invalid scene) prints one
line ``granular-graph: error: ...`` on stderr and exits with code 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import networkx as nx

from .errors import GranularGraphError
from .propagation import Propagation, propagate
from .topologies import load_scene, paper_network

__all__ = ["main", "format_table"]

PROG = "granular-graph"


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise _UsageError(message)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Predict stress waves through networks of granular chains.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    def excitation(q):
        g = q.add_mutually_exclusive_group()
        g.add_argument("--amplitude", type=float, metavar="F", help="incident particle force (N) at every source")
        g.add_argument("--striker-velocity", type=float, metavar="V", help="striker velocity (m/s) at every source")
        q.add_argument("--trailing", action="store_true", help="carry trailing trains, not only leading pulses")
        q.add_argument("--json", action="store_true", help="print one JSON object")
        q.add_argument("--plot", metavar="FILE.png", help="draw the network coloured by leading amplitude")

    pr = sub.add_parser("predict", help="analytic pass over a scene file")
    pr.add_argument("scene", metavar="SCENE.toml")
    excitation(pr)
    de = sub.add_parser("demo", help="the seed's paper network, N = 4, alpha = 35 degrees")
    excitation(de)
    return p


def format_table(G: nx.DiGraph, result: Propagation) -> str:
    """The exits table as aligned text.

    Examples
    --------
    >>> from granular_graph.topologies import chain
    >>> G = chain(10)
    >>> print(format_table(G, propagate(G, amplitude=10.0)).splitlines()[-1])  # doctest: +NORMALIZE_WHITESPACE
    exit  0  10  2.302585  241.08  S0 C0 M0
    """
    lines = [f"scene: {G.graph.get('name', 'scene')}"]
    for s, (a, t) in result.incident.items():
        lines.append(f"incident at {s}: {a:.6g} N at t = {t * 1e6:.6g} us")
    lines.append("leading pulse at every exit:")
    rows = [("node", "r", "amplitude_N", "log_amplitude", "time_us", "path")]
    for row in result.exits:
        rows.append(
            (
                str(row.node),
                "-" if row.r is None else f"{row.r:.6g}",
                f"{row.amplitude:.6g}",
                f"{row.log_amplitude:.6f}",
                f"{row.time * 1e6:.2f}",
                " ".join(f"{k}{v}" for k, v in row.path.items()),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    return "\n".join(lines)


def _run(args) -> int:
    if args.command == "demo":
        G = paper_network(4, alpha_deg=35.0)
    else:
        G = load_scene(args.scene)
    result = propagate(
        G,
        amplitude=args.amplitude,
        striker_velocity=args.striker_velocity,
        leading_only=not args.trailing,
    )
    if args.plot:
        from .plotting import plot_network

        path = Path(args.plot)
        if path.suffix.lower() != ".png":
            raise _UsageError(f"--plot {args.plot}: give a .png file name")
        try:
            plot_network(G, result).savefig(path, dpi=150)
        except OSError as exc:
            raise _UsageError(f"--plot {args.plot}: {exc.strerror or exc}") from None
    if args.json:
        payload = {"scene": str(G.graph.get("name", "scene")), **result.to_dict()}
        json.dump(payload, sys.stdout, indent=2, default=_json_default)
        sys.stdout.write("\n")
    else:
        print(format_table(G, result))
        if args.plot:
            print(f"plot written to {args.plot}")
    return 0


def _json_default(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return str(value)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``granular-graph`` command; returns the exit code."""
    try:
        args = _parser().parse_args(argv)
        return _run(args)
    except (_UsageError, GranularGraphError) as exc:
        print(f"{PROG}: error: {exc}".replace("\n", " "), file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
