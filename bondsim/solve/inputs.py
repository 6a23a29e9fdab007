"""Input signals per simulation, without touching the compiled model.

The generated code calls every Input signal (and each of its time derivatives)
through an :class:`InputSignal` installed once when the model is compiled.  It
calls the implementation of the simulation running in the current thread (a
context variable, so simulations in several threads each see their own), or
the signal's declared default.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any

_active: ContextVar[dict | None] = ContextVar("bondsim_inputs", default=None)


class InputSignal:
    """What the generated code calls for one Input signal (or derivative) ``key``."""

    def __init__(self, key: str, default: Callable):
        self.key, self.default = key, default

    def __call__(self, *args: Any) -> Any:
        table = _active.get()
        impl = table.get(self.key) if table is not None else None
        return (impl or self.default)(*args)


@contextmanager
def active(table: dict) -> Iterator[None]:
    """Within the block, this thread's Input signals are ``table`` {derivative name: callable}."""
    token = _active.set(table)
    try:
        yield
    finally:
        _active.reset(token)
