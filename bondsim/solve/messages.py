"""SUNDIALS messages: scikit-sundae prints every solver error message to stdout,
and SUNDIALS' logger writes each warning (such as "t + h = t on the next step",
ten times per solver object) to stderr.

During a solve the error messages are collected per thread instead (other
threads' output passes through untouched); the run carries them in its
SimulationError or reports them once, as one warning.  The logger's warnings go
to the null device, unless the user chose a destination with SUNDIALS'
``SUNLOGGER_WARNING_FILENAME``: the error that follows them says what failed.
"""

from __future__ import annotations

import io
import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

os.environ.setdefault("SUNLOGGER_WARNING_FILENAME", os.devnull)  # read when a SUNDIALS context is made

_local = threading.local()
_lock = threading.Lock()
_depth = 0
_original: TextIO | None = None


class _Router(io.TextIOBase):
    """stdout that sends a collecting thread's writes to its buffer."""

    def __init__(self, target: TextIO):
        self.target = target

    def write(self, text: str) -> int:
        buffer = getattr(_local, "buffer", None)
        return buffer.write(text) if buffer is not None else self.target.write(text)

    def flush(self) -> None:
        self.target.flush()


@contextmanager
def collected() -> Iterator[list[str]]:
    """Collect what the solvers print in this thread; yields the list of messages
    (filled when the block ends)."""
    global _depth, _original
    messages: list[str] = []
    outer = getattr(_local, "buffer", None)
    _local.buffer = io.StringIO()
    with _lock:
        if _depth == 0:
            _original = sys.stdout
            sys.stdout = _Router(sys.stdout)
        _depth += 1
    try:
        yield messages
    finally:
        text = _local.buffer.getvalue()
        _local.buffer = outer
        with _lock:
            _depth -= 1
            if _depth == 0 and isinstance(sys.stdout, _Router):
                sys.stdout = _original
        messages.extend(line.strip() for line in text.splitlines() if line.strip())


def summary(messages: list[str], limit: int = 3) -> str:
    """The distinct messages, the first ``limit`` of them, with a count of the rest."""
    distinct = list(dict.fromkeys(messages))
    text = "; ".join(distinct[:limit])
    if len(distinct) > limit:
        text += f" (and {len(distinct) - limit} more)"
    return text
