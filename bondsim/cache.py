"""On-disk cache of generated model code, keyed by a hash of the reduced model.

Code generation (sympy cse and forward-mode differentiation) is the costly
part of compile(); the reduced equations are cheap to obtain and determine the
generated source exactly, so a second compile() of the same model — in any
process — reuses it.  Location: ``$BONDSIM_CACHE`` or ``~/.cache/bondsim``;
``BONDSIM_CACHE=off`` disables it.  Entries hold only source text that bondsim
generated itself (bondsim.native keeps the C source and library beside it).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import sympy

FORMAT = 2  # bump when the code generator's output changes


def cache_dir() -> Path | None:
    where = os.environ.get("BONDSIM_CACHE", "")
    if where.lower() in ("off", "0", "no", "false"):
        return None
    return Path(where) if where else Path.home() / ".cache" / "bondsim"


def model_key(reduced, layout) -> str:
    """sha256 over everything the generated code depends on."""
    from .structure import TornBlock

    h = hashlib.sha256(f"bondsim-codegen-{FORMAT}".encode())

    def add(obj):
        h.update(sympy.srepr(obj).encode() if isinstance(obj, sympy.Basic) else repr(obj).encode())
        h.update(b"\0")

    for group in (layout.states, layout.tears, layout.params, layout.modes):
        add([s.name for s in group])
    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            add(("torn", [s.name for s in item.tears]))
            for a in item.assigns:
                add(a.var), add(a.expr)
            for r in item.residuals:
                add(r)
        else:
            add(item.var), add(item.expr)
    for s, d in reduced.derivatives.items():
        add((s.name, d.name))
    for v in reduced.flat.variables.values():
        add(v.name)
        if v.symbol in reduced.observables:
            add(reduced.observables[v.symbol])
    for r in reduced.relations:
        add(r.indicator)
    for e in reduced.events:
        add(e.indicator), add(e.active), add(e.direction)
    return h.hexdigest()


def load(key: str):
    folder = cache_dir()
    path = folder / f"{key}.json" if folder else None
    if path is None or not path.is_file():
        return None
    try:
        entry = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return entry if entry.get("key") == key and entry.get("format") == FORMAT else None


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename: parallel
    workers never read (or load) half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    if isinstance(data, bytes):
        part.write_bytes(data)
    else:
        part.write_text(data)
    part.replace(path)


def store(key: str, source: str) -> None:
    folder = cache_dir()
    if folder is None:
        return
    try:
        write_atomic(folder / f"{key}.json", json.dumps({"key": key, "format": FORMAT, "source": source}))
    except OSError:
        pass  # a read-only home is no reason to fail a compile
