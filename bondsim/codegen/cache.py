"""On-disk cache of generated model code, keyed by a hash of the model.

Code generation is the costly part of compile(); the reduced equations
determine the generated code exactly, so a second compile() of the same model
— in any process — reuses it.  An entry ``<key>.json`` holds the Python source
with its sha256 and the sha256 of the compiled library ``<key>.so`` beside it;
both are checked before the source is executed or the library loaded.  An
entry that fails a check (truncated, zeroed, edited, swapped, incomplete) is
discarded and rebuilt: never a crash, never a stale result.

Location: ``$BONDSIM_CACHE``, else the user cache folder of platformdirs
(``~/.cache/bondsim`` on Linux); ``BONDSIM_CACHE=off`` disables the cache.  The
folder is created private (mode 0700); files are written through temporary
files from :mod:`tempfile` and renamed into place, so parallel workers never
read half a file.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.util
import json
import marshal
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from types import CodeType

import platformdirs
import sympy

from ..structure import ReducedModel, TornBlock
from .plan import Layout

FORMAT = 3  # bump when the generated code or the entry layout changes
_OFF = ("off", "0", "no", "false")


def cache_dir() -> Path | None:
    """The cache folder (not necessarily existing yet), or None when switched off."""
    where = os.environ.get("BONDSIM_CACHE", "")
    if where.lower() in _OFF:
        return None
    return Path(where) if where else Path(platformdirs.user_cache_dir("bondsim"))


def _private(folder: Path) -> Path:
    if not folder.is_dir():
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        os.chmod(folder, 0o700)
    return folder


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file of the same folder and a rename."""
    _private(path.parent)
    raw = data.encode() if isinstance(data, str) else data
    fd, part = tempfile.mkstemp(dir=path.parent, prefix=".", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.replace(part, path)
    except BaseException:
        Path(part).unlink(missing_ok=True)
        raise


@dataclass
class Entry:
    """A verified cache entry: the Python source and the recorded sha256 of the library."""

    key: str
    source: str
    library_sha256: str | None


def library_path(key: str) -> Path | None:
    """Where the compiled library of entry ``key`` lives (None with the cache off)."""
    folder = cache_dir()
    return folder / f"{key}.so" if folder else None


def load(key: str) -> tuple[Entry | None, str | None]:
    """(the verified entry or None, what was wrong with a damaged one or None)."""
    folder = cache_dir()
    path = folder / f"{key}.json" if folder else None
    if path is None or not path.is_file():
        return None, None
    try:
        data = json.loads(path.read_bytes())
        source, recorded = data["source"], data["source_sha256"]
        ok = data["key"] == key and data["format"] == FORMAT
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return None, f"unreadable entry {path.name} ({type(exc).__name__})"
    if not ok or not isinstance(source, str):
        return None, f"entry {path.name} of another key or format"
    if sha256(source.encode()) != recorded:
        return None, f"the Python source of {path.name} does not match its sha256"
    return Entry(key, source, data.get("library_sha256")), None


def store(key: str, source: str, library_sha256: str | None) -> None:
    """Record the entry ``key`` (a read-only cache folder is no reason to fail a compile)."""
    folder = cache_dir()
    if folder is None:
        return
    entry = {
        "key": key,
        "format": FORMAT,
        "source_sha256": sha256(source.encode()),
        "library_sha256": library_sha256,
        "source": source,
    }
    with contextlib.suppress(OSError):
        write_atomic(folder / f"{key}.json", json.dumps(entry))


def write_checked(path: Path, payload: bytes) -> None:
    """Store ``payload`` with its sha256 in front (see :func:`read_checked`)."""
    with contextlib.suppress(OSError):
        write_atomic(path, sha256(payload).encode() + b"\n" + payload)


def read_checked(path: Path) -> bytes | None:
    """The payload :func:`write_checked` stored at ``path``; None if absent, and None
    with a warning if it does not match its sha256 (then it is rebuilt)."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    recorded, _, payload = data.partition(b"\n")
    if recorded.decode(errors="replace") != sha256(payload):
        warnings.warn(f"bondsim: damaged code cache entry discarded and rebuilt: {path.name}", stacklevel=3)
        return None
    return payload


def read_entry(name: str) -> bytes | None:
    """The checked payload of the cache entry ``name`` (:func:`read_checked`); None without a cache."""
    folder = cache_dir()
    return None if folder is None else read_checked(folder / name)


def write_entry(name: str, payload: bytes) -> None:
    """Store the cache entry ``name`` with its sha256 (:func:`write_checked`); nothing without a cache."""
    folder = cache_dir()
    if folder is not None:
        write_checked(folder / name, payload)


def _code_path(key: str) -> Path | None:
    folder = cache_dir()
    return folder / f"{key}.{importlib.util.MAGIC_NUMBER.hex()}.pyc" if folder else None


def load_code(key: str, source: str) -> CodeType | None:
    """The compiled Python ``source`` of entry ``key`` for this Python version, if kept and intact."""
    path = _code_path(key)
    payload = read_checked(path) if path is not None else None
    if payload is None or payload[:64] != sha256(source.encode()).encode():
        return None
    try:
        code = marshal.loads(payload[64:])
    except (EOFError, ValueError, TypeError):
        return None
    return code if isinstance(code, CodeType) else None


def store_code(key: str, source: str, code: CodeType) -> None:
    """Keep ``code``, compiled from ``source`` (compiling a large source costs more than loading it)."""
    path = _code_path(key)
    if path is not None:
        write_checked(path, sha256(source.encode()).encode() + marshal.dumps(code))


def verified_bytes(path: Path, expected: str | None) -> bool:
    """Whether the file at ``path`` exists and has the sha256 ``expected``."""
    if expected is None:
        return False
    try:
        return sha256(path.read_bytes()) == expected
    except OSError:
        return False


def load_text(name: str) -> str | None:
    """A text kept in the cache under ``name`` (e.g. a printed EOS function), if intact."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        data = json.loads((folder / f"{name}.json").read_bytes())
        text = data["text"]
        return text if isinstance(text, str) and sha256(text.encode()) == data["sha256"] else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def store_text(name: str, text: str) -> None:
    folder = cache_dir()
    if folder is not None:
        with contextlib.suppress(OSError):
            write_atomic(folder / f"{name}.json", json.dumps({"sha256": sha256(text.encode()), "text": text}))


_PATTERNS = (
    "*.json",
    "*.so",
    "*.c",
    "*.sha256",
    "*.reduced",
    "*.pyc",
    "functions/*.json",
    ".*.part",
    "functions/.*.part",
)


def _files(folder: Path) -> list[Path]:
    return sorted({f for pattern in _PATTERNS for f in folder.glob(pattern) if f.is_file()})


def cache_info() -> dict:
    """Where the cache is and what it holds: {"path", "enabled", "format", "entries",
    "libraries", "files", "bytes"}."""
    folder = cache_dir()
    info: dict = {"path": str(folder) if folder else None, "enabled": folder is not None, "format": FORMAT}
    files = _files(folder) if folder is not None and folder.is_dir() else []
    info["entries"] = sum(1 for f in files if f.parent == folder and f.suffix == ".json")
    info["libraries"] = sum(1 for f in files if f.suffix == ".so")
    info["files"] = len(files)
    info["bytes"] = sum(f.stat().st_size for f in files)
    return info


def clear_cache() -> int:
    """Delete bondsim's files from the cache folder (nothing else in it); returns how many."""
    folder = cache_dir()
    if folder is None or not folder.is_dir():
        return 0
    files = _files(folder)
    for f in files:
        f.unlink(missing_ok=True)
    return len(files)


@functools.cache
def sources_digest() -> str:
    """sha256 of the source files of the structural passes and of the code generator:
    a changed generator never meets code it generated before."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for path in sorted([*root.joinpath("structure").glob("*.py"), *root.joinpath("codegen").glob("*.py")]):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


@functools.cache
def _symbol_token(sym: sympy.Symbol) -> str:
    return f"S{sym.name!r}{sorted(sym.assumptions0.items())!r}"


def serial(expr: object) -> str:
    """An exact, unambiguous text of an expression tree in prefix form (class and
    arity of every node; symbol names, exact numbers): what sympy's ``srepr``
    gives, in linear time."""
    if not isinstance(expr, sympy.Basic):
        return repr(expr)
    out, stack = [], [expr]
    while stack:
        node = stack.pop()
        if node.args:
            out.append(f"{type(node).__name__}/{len(node.args)}")
            stack.extend(reversed(node.args))
        elif isinstance(node, sympy.Float):
            out.append(f"F{node._mpf_!r}")
        elif isinstance(node, sympy.Symbol):
            out.append(_symbol_token(node))
        else:
            out.append(f"{type(node).__name__}:{node}")
    return " ".join(out)


def model_key(reduced: ReducedModel, layout: Layout) -> str:
    """sha256 over everything the generated code depends on."""
    h = hashlib.sha256(f"bondsim-codegen-{FORMAT}-{sources_digest()}".encode())

    def add(obj: object) -> None:
        h.update(serial(obj).encode())
        h.update(b"\0")

    for group in (layout.states, layout.tears, layout.params, layout.modes):
        add([s.name for s in group])
    for item in reduced.sequence:
        if isinstance(item, TornBlock):
            add(("torn", [s.name for s in item.tears]))
            for a in item.assigns:
                add(a.var)
                add(a.expr)
            for r in item.residuals:
                add(r)
        else:
            add(item.var)
            add(item.expr)
    for s, d in reduced.derivatives.items():
        add((s.name, d.name))
    for v in reduced.flat.variables.values():
        add(v.name)
        if v.symbol in reduced.observables:
            add(reduced.observables[v.symbol])
    for r in reduced.relations:
        add(r.indicator)
    for e in reduced.events:
        add(e.indicator)
        add(e.active)
        add(e.direction)
    return h.hexdigest()
