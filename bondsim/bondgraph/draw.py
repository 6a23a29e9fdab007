"""Pictures of a System as a bond graph (half-arrows, causal strokes) and as a word bond graph.

Layout: graphviz's ``dot`` when pygraphviz is installed, else networkx's Kamada–Kawai layout;
drawn with matplotlib (PNG, SVG or PDF by the file suffix).
"""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np

from ..component import Component
from ..domains import Hydraulic, Thermal, Translational
from .causality import assign
from .graph import bond_graph, connection_sets, leaves


def _figure(figsize: tuple[float, float]):
    """A new figure and axes on the file-only Agg backend (matplotlib is imported on first drawing:
    compiling a model with the energy audit imports this package, not a plotting library)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=figsize)


POWER_VARIABLES = {Translational: "F, v", Hydraulic: "p, Q", Thermal: "T, Q̇"}


def _layout(graph: nx.Graph) -> dict:
    try:
        return nx.nx_agraph.graphviz_layout(graph, prog="dot")
    except (ImportError, OSError):
        return nx.kamada_kawai_layout(nx.Graph(graph)) if len(graph) > 1 else {n: (0.0, 0.0) for n in graph}


def _bond(ax, tail: np.ndarray, head: np.ndarray, stroke_at_head: bool | None, span: float) -> None:
    """A bond: line, half-arrow at the head, causal stroke at the end that receives the effort."""
    d = head - tail
    length = float(np.hypot(*d)) or 1.0
    u, n = d / length, np.array([-d[1], d[0]]) / length
    gap, barb = min(0.3 * length, 0.06 * span), 0.03 * span  # clear of the labels
    a, b = tail + gap * u, head - gap * u
    ax.plot(*zip(a, b, strict=True), color="k", lw=1.2)
    ax.plot(*zip(b, b - barb * u + barb * n, strict=True), color="k", lw=1.2)
    if stroke_at_head is not None:
        end = b if stroke_at_head else a
        ax.plot(*zip(end - 0.6 * barb * n, end + 0.6 * barb * n, strict=True), color="tab:red", lw=2.2)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def draw(system: Component, path: str | Path) -> Path:
    """Draw the bond graph of ``system`` with half-arrows and causal strokes; returns the path."""
    bg = bond_graph(system)
    strokes, _, _ = assign(bg)
    pos = {n: np.asarray(p, dtype=float) for n, p in _layout(bg.graph).items()}
    span = np.ptp(np.array(list(pos.values())), axis=0).max() if len(pos) > 1 else 1.0
    fig, ax = _figure((max(6, len(pos) * 0.5), max(4, len(pos) * 0.35)))
    for u, v, k in bg.bonds():
        setter = strokes.get(k)
        _bond(ax, pos[u], pos[v], None if setter is None else setter == u, span)
    for node, data in bg.graph.nodes(data=True):
        label = data["kind"] if data["component"] is None else f"{data['kind']}:{data['component']}"
        x, y = pos[node]
        ax.text(
            x,
            y,
            label,
            ha="center",
            va="center",
            fontsize=8,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.6"},
        )
    ax.margins(0.08)
    ax.set_axis_off()
    ax.set_title(f"bond graph of {system.name}  (red stroke: the end that receives the effort)")
    return _save(fig, path)


def word_graph(system: Component) -> nx.Graph:
    """Components as nodes (``kind="component"``); a connection of two ports is one edge, a
    connection of more ports a small junction node (``kind="junction"``) with an edge to each;
    edges are labelled with the power variables of their domain."""
    graph = nx.Graph()
    sets = connection_sets(system)
    members: dict[int, list] = {}
    for leaf in leaves(system):
        graph.add_node(leaf.path or leaf.name, kind="component")
        for port in leaf.ports.values():
            members.setdefault(sets.get(id(port), id(port)), []).append(port)
    for ports in members.values():
        names = [p.owner.path or p.owner.name for p in ports]
        label = POWER_VARIABLES.get(ports[0].domain, "e, f")
        if len(ports) == 2:
            graph.add_edge(*names, label=label)
        elif len(ports) > 2:
            hub = f"node {ports[0].path}"
            graph.add_node(hub, kind="junction")
            graph.add_edges_from(((hub, n) for n in names), label=label)
    return graph


def draw_word(system: Component, path: str | Path) -> Path:
    """Draw the word bond graph of ``system`` (components and their power connections)."""
    graph = word_graph(system)
    pos = _layout(graph)
    components = [n for n, kind in graph.nodes(data="kind") if kind == "component"]
    junctions = [n for n in graph if n not in components]
    fig, ax = _figure((11, 8))
    nx.draw_networkx_nodes(graph, pos, nodelist=components, ax=ax, node_color="#dde8f6", node_size=2200)
    nx.draw_networkx_nodes(graph, pos, nodelist=junctions, ax=ax, node_color="k", node_size=30)
    nx.draw_networkx_labels(graph, pos, labels={n: n.split(".")[-1] for n in components}, ax=ax, font_size=8)
    nx.draw_networkx_edges(graph, pos, ax=ax)
    labels = {(u, v): d["label"] for u, v, d in graph.edges(data=True)}
    nx.draw_networkx_edge_labels(graph, pos, edge_labels=labels, ax=ax, font_size=6)
    ax.set_axis_off()
    ax.set_title(f"word bond graph of {system.name}  (dots: connection nodes)")
    return _save(fig, path)
