"""The whole compile in the code cache, keyed by the component tree before flattening.

A warm compile() of a model built the same way as before skips flattening, the
unit check, the structural passes and code generation: the key is computed from
the live component tree, and the entry holds the flat equations and the
ReducedModel (pickled, verified by its sha256 before it is read, as
:mod:`bondsim.codegen.reduced_cache` does) with the key of the generated code
(whose entry verifies the Python source and the C library in turn).

The key is a sha256 over

- every object reachable from the root component through instance attributes:
  numbers, strings, containers, numpy arrays, sympy expressions (sympy Dummy
  symbols numbered in the order the walk meets them, so the key does not depend
  on the process), and the class and attributes of any other object (a
  component, port, medium, table ...); a function or bound method by its module,
  qualified name, defaults and closure;
- the source of every module such an object or class comes from (bondsim with
  its components and models in full, as they also determine the equations);
- the compile options, and the versions of Python, sympy and numpy.

An object the walk cannot read (an extension object without attributes, a
function defined outside a source file) makes the model uncacheable here: its
compile takes the ordinary path, where the flat model's own key still spares the
structural passes.  Models with implemented functions (tables, signals, opaque
media) are not stored either: those function classes are created by the
components' equations, which a warm hit does not run.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import io
import marshal
import os
import pickle
import platform
import sys
import sysconfig
import types
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy

from . import cache, reduced_cache

if TYPE_CHECKING:
    from ..component import Component
    from ..flatten import FlatModel
    from ..structure import ReducedModel

FORMAT = 1
_STDLIB = str(Path(sysconfig.get_paths()["stdlib"]).resolve())
MAX_DEPTH = 200  # attribute nesting beyond this is not walked: the model is not cached


class Unkeyable(Exception):
    """The component tree holds something the key cannot describe."""


_digests: dict[tuple[str, int, int], str] = {}
_class_modules: dict[type, tuple[str, ...]] = {}
_SCALARS = {type(None), bool, int, float, complex, str, bytes}  # the modules of a class and its bases


def _file_digest(path: str) -> str:
    """sha256 of a file, read again whenever its modification time or size changed
    (a module edited and reloaded in a running session gets a new key)."""
    st = os.stat(path)
    stamp = (path, st.st_mtime_ns, st.st_size)
    if stamp not in _digests:
        _digests[stamp] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return _digests[stamp]


def package_digest() -> str:
    """sha256 of every Python source of bondsim (with bondsim.components and bondsim.models)
    and of the TOML data the models read."""
    h = hashlib.sha256()
    for root in map(Path, _package_roots()):
        for path in sorted([*root.rglob("*.py"), *root.rglob("*.toml")]):
            h.update(f"{path.relative_to(root)} {_file_digest(str(path))}".encode())
    return h.hexdigest()


@functools.cache
def _package_roots() -> tuple[str, ...]:
    """The folders of bondsim, bondsim.components and bondsim.models (without importing the latter)."""
    roots = [Path(__file__).resolve().parent.parent]
    for name in ("bondsim.components", "bondsim.models"):
        spec = importlib.util.find_spec(name)
        roots += [Path(p).resolve() for p in (spec.submodule_search_locations or [] if spec else [])]
    return tuple(str(r) for r in roots)


@functools.cache
def _module_file(module_name: str | None) -> str | None:
    """The source file of a module the key must read ('' for bondsim's own and the
    stdlib, already covered), or None if it has none."""
    if module_name and module_name.split(".")[0] in ("sympy", "numpy", "builtins"):
        return ""
    path = getattr(sys.modules.get(module_name or ""), "__file__", None)
    if not path or not Path(path).is_file():
        return None
    resolved = str(Path(path).resolve())
    return "" if resolved.startswith((*_package_roots(), _STDLIB)) else resolved


class _Fingerprint:
    """Feeds a canonical text of an object graph into a sha256."""

    def __init__(self) -> None:
        self.texts: list[str] = []
        self.blobs: list[bytes] = []  # (array and byte-code contents, hashed with the texts)
        self.seen: dict[int, int] = {}  # id → visit number, for shared objects and cycles
        self.keep: list[object] = []  # keeps visited objects alive, so ids stay unique
        self.dummies: dict[sympy.Dummy, int] = {}
        self.dummy_texts: dict[sympy.Dummy, str] = {}
        self.files: set[str] = set()

    def digest(self) -> str:
        h = hashlib.sha256("\0".join(self.texts).encode())
        for blob in self.blobs:
            h.update(blob)
        return h.hexdigest()

    def module_source(self, module_name: str | None) -> None:
        """The module's source file joins the key (bondsim's own sources are in it already,
        the standard library by Python's version)."""
        path = _module_file(module_name)
        if path is None:
            raise Unkeyable(f"module {module_name!r} has no source file")
        if path:
            self.files.add(path)

    def cls(self, c: type) -> None:
        self.texts.append(f"class {c.__module__}.{c.__qualname__}")
        if c not in _class_modules:
            _class_modules[c] = tuple({base.__module__ for base in c.__mro__ if base is not object})
        for module in _class_modules[c]:
            self.module_source(module)

    def add(self, obj: Any, depth: int = 0) -> None:
        kind = type(obj)
        if kind in _SCALARS:
            self.texts.append(f"{kind.__name__}:{obj!r}")
            return
        if kind is sympy.Dummy or kind is sympy.Symbol:
            self.texts.append(self.expression(obj))
            return
        if depth > MAX_DEPTH:
            raise Unkeyable("object graph too deep")
        if obj is None or isinstance(obj, (bool, int, float, complex, str, bytes)):
            self.texts.append(f"{type(obj).__name__}:{obj!r}")
            return
        if isinstance(obj, sympy.Basic):
            self.texts.append(self.expression(obj))
            return
        if isinstance(obj, (np.ndarray, np.generic)):
            a = np.asarray(obj)
            if a.dtype == object:
                raise Unkeyable("numpy array of Python objects")
            self.texts.append(f"ndarray {a.dtype.str} {a.shape}")
            self.blobs.append(np.ascontiguousarray(a).tobytes())
            return
        if id(obj) in self.seen:
            self.texts.append(f"ref {self.seen[id(obj)]}")
            return
        self.seen[id(obj)] = len(self.seen)
        self.keep.append(obj)
        self.compound(obj, depth + 1)

    def value(self, obj: Any, depth: int) -> None:
        """``add``, with a scalar's text appended here (most attributes are scalars: no call)."""
        kind = type(obj)
        if kind in _SCALARS:
            self.texts.append(f"{kind.__name__}:{obj!r}")
        else:
            self.add(obj, depth)

    def container(self, obj: list | tuple | dict | set | frozenset, depth: int) -> None:
        self.texts.append(f"{type(obj).__name__} {len(obj)}")
        if isinstance(obj, (list, tuple)):
            for item in obj:
                self.value(item, depth)
        elif isinstance(obj, dict):
            for k, v in obj.items():
                self.add(k, depth)
                self.add(v, depth)
        else:  # a set: its elements' texts in sorted order
            for text in sorted(self.text_of(item) for item in obj):
                self.texts.append(text)

    def compound(self, obj: Any, depth: int) -> None:
        if isinstance(obj, (list, tuple, dict, set, frozenset)):
            self.container(obj, depth)
        elif isinstance(obj, type):
            self.cls(obj)
        elif isinstance(obj, types.MethodType):
            self.texts.append("method")
            self.add(obj.__func__, depth)
            self.add(obj.__self__, depth)
        elif isinstance(obj, types.FunctionType):
            self.function(obj, depth)
        elif isinstance(obj, functools.partial):
            self.texts.append("partial")
            for part in (obj.func, obj.args, obj.keywords):
                self.add(part, depth)
        elif isinstance(obj, types.ModuleType):
            self.texts.append(f"module {obj.__name__}")
        else:
            self.instance(obj, depth)

    def function(self, f: types.FunctionType, depth: int) -> None:
        self.texts.append(f"function {f.__module__}.{f.__qualname__}")
        if not (f.__module__ is None and f.__code__.co_filename.startswith("<lambdifygenerated")):
            self.module_source(f.__module__)  # (sympy.lambdify's functions: their code is all there is)
        self.code(f.__code__)
        self.add(f.__defaults__, depth)
        self.add(f.__kwdefaults__, depth)
        self.add(tuple(c.cell_contents for c in f.__closure__ or ()), depth)

    def code(self, code: types.CodeType) -> None:
        """A function's byte code, constants (nested code objects likewise) and names."""
        blob = marshal.dumps(code.co_code)
        self.texts.append(f"code {len(blob)}")  # (a blob's length: the stream of blobs stays unambiguous)
        self.blobs.append(blob)
        self.texts.append(repr((code.co_names, code.co_varnames, code.co_freevars)))
        for const in code.co_consts:
            if isinstance(const, types.CodeType):
                self.code(const)
            else:
                self.texts.append(f"{type(const).__name__}:{const!r}")

    def instance(self, obj: Any, depth: int) -> None:
        state = getattr(obj, "__dict__", None)
        slots = _slots(type(obj))
        if state is None and not slots:
            raise Unkeyable(f"an object of type {type(obj).__qualname__} has no attributes to key")
        self.cls(type(obj))
        texts = self.texts
        for name, value in sorted((state or {}).items()):
            if name == "timings":  # a System's record of its last compile
                continue
            texts.append(name)
            kind = type(value)
            if kind in _SCALARS:  # (most attributes: their text here, no call)
                texts.append(f"{kind.__name__}:{value!r}")
            else:
                self.add(value, depth)
        for name in slots:
            if name != "__dict__" and hasattr(obj, name):
                self.texts.append(name)
                self.add(getattr(obj, name), depth)

    def text_of(self, item: Any) -> str:
        """The key text of one element of a set (sets have no order; their texts are sorted)."""
        sub = _Fingerprint()
        sub.dummies = self.dummies
        sub.add(item)
        self.files |= sub.files
        return sub.digest()

    def expression(self, expr: sympy.Basic) -> str:
        """An expression's exact text, sympy Dummies by the order they are met."""
        if isinstance(expr, sympy.Dummy):  # (most attributes: a component's own symbols)
            text = self.dummy_texts.get(expr)
            if text is None:
                number = self.dummies.setdefault(expr, len(self.dummies))
                text = self.dummy_texts[expr] = f"D{number}{expr.name!r}{expr._assumptions0!r}"
            return text
        if type(expr) is sympy.Symbol:
            return f"S{expr.name!r}{expr._assumptions0!r}"
        out, stack = [], [expr]
        while stack:
            node = stack.pop()
            if isinstance(node, sympy.Dummy):
                number = self.dummies.setdefault(node, len(self.dummies))
                out.append(f"D{number}{node.name!r}{node._assumptions0!r}")
            elif hasattr(node, "_imp_"):
                raise Unkeyable("implemented function in a component attribute")
            elif node.args:
                out.append(f"{type(node).__name__}/{len(node.args)}")
                stack.extend(reversed(node.args))
            else:
                out.append(cache.serial(node))
        return " ".join(out)


#: class -> its ``__slots__`` names (a dict: functools.cache's typing refuses a class argument)
_SLOTS: dict[type, tuple[str, ...]] = {}


def _slots(kind: type) -> tuple[str, ...]:
    """The ``__slots__`` names of a class and its bases."""
    if kind not in _SLOTS:
        _SLOTS[kind] = tuple(s for c in kind.__mro__ for s in getattr(c, "__slots__", ()))
    return _SLOTS[kind]


def tree_key(root: Component, options: dict) -> str | None:
    """sha256 of the component tree ``root`` and the compile ``options``, or None if
    something in the tree cannot be keyed (the compile then takes the ordinary path)."""
    fp = _Fingerprint()
    fp.texts.append(f"bondsim-tree-{FORMAT}-{reduced_cache.FORMAT}-{cache.FORMAT}-{package_digest()}")
    fp.texts.append(f"{platform.python_version()} sympy {sympy.__version__} numpy {np.__version__}")
    fp.add(sorted(options.items()))
    try:
        fp.add(root)
        for path in sorted(fp.files):
            fp.texts.append(f"{path} {_file_digest(path)}")
    except (Unkeyable, OSError, RecursionError):
        return None
    return fp.digest()


def store(key: str, flat: FlatModel, reduced: ReducedModel, code_key: str, has_functions: bool) -> None:
    """Keep the flat equations and ``reduced`` for the next compile of the same tree."""
    if cache.cache_dir() is None or has_functions:
        return
    state = reduced_cache.packed(reduced, code_key)
    state["equations"], state["initial_equations"] = flat.equations, flat.initial_equations
    out = io.BytesIO()
    try:
        reduced_cache.Pickler(out, flat).dump(state)
    except (pickle.PicklingError, TypeError, AttributeError):
        return
    cache.write_entry(f"{key}.compiled", out.getvalue())


def load(key: str, root: Component) -> tuple[FlatModel, ReducedModel, str] | None:
    """(flat model, reduced model, key of its code) of the tree ``root`` from the cache, or
    None.  The declarations and events come from the live tree (the events' affects are
    its callables); the equations and the reduced structure from the entry."""
    from ..flatten import declarations

    payload = cache.read_entry(f"{key}.compiled")
    if payload is None:
        return None
    flat = declarations(root)
    try:
        state = reduced_cache.Unpickler(payload, flat).load()
        flat.equations, flat.initial_equations = state["equations"], state["initial_equations"]
        reduced = reduced_cache.unpacked(state, flat)
    except (pickle.UnpicklingError, EOFError, AttributeError, TypeError, ValueError, KeyError, IndexError):
        return None
    return flat, reduced, state["code_key"]
