"""Executable documentation: the Python blocks and shell commands of README.md and docs/*.md.

A Markdown document is read as a sequence of fenced blocks:

* a ```` ```python ```` block is executed; all Python blocks of one document share one namespace and
  run in order, in a scratch working directory (where ``docs/`` links to the repository's, for its data);
* a ```` ```console ```` block holds shell commands, each on a line starting with ``$ ``, followed by
  the output it prints;
* a plain fence (```` ``` ```` or ```` ```text ````) right after a Python block is that block's
  pasted output;
* ``<!-- snippet: skip -->`` on the line before a block leaves it out (an excerpt, not a program).

Pasted output is compared with what the code prints: numbers to a relative tolerance (default 1e-4,
``<!-- snippet: rtol=1e-2 -->`` before the code block widens it, for a number that depends on where
the solver's steps fall), the text between numbers exactly up to white space; ``...`` in the pasted
output stands for any text (for timings).  Run as a script with ``--update FILE...`` to paste the
current outputs into the documents.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FENCE = re.compile(r"^```(\w*)\s*$")
MARKER = re.compile(r"^<!--\s*snippet:\s*(.*?)\s*-->\s*$")
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
DEFAULT_RTOL = 1e-4


@dataclass
class Block:
    """One fenced block: its language, body lines, the options of a marker before it, and where."""

    lang: str
    lines: list[str]
    start: int  # index of the first body line in the document
    options: dict[str, str] = field(default_factory=dict)
    output: Block | None = None  # the pasted-output block that follows a code block

    @property
    def text(self) -> str:
        return "\n".join(self.lines)


def _options(marker: str | None) -> dict[str, str]:
    if not marker:
        return {}
    pairs = (item.partition("=") for item in marker.split())
    return {key: value for key, _, value in pairs}


def parse(text: str) -> list[Block]:
    """The document's code blocks, each with its pasted output attached."""
    lines, blocks, marker, k = text.splitlines(), [], None, 0
    while k < len(lines):
        match = FENCE.match(lines[k])
        if match is None:
            found = MARKER.match(lines[k])
            marker = found.group(1) if found else (marker if not lines[k].strip() else None)
            k += 1
            continue
        end = next(j for j in range(k + 1, len(lines)) if lines[j].startswith("```"))
        blocks.append(Block(match.group(1), lines[k + 1 : end], k + 1, _options(marker)))
        marker, k = None, end + 1
    return _attach_outputs(blocks, lines)


def _attach_outputs(blocks: list[Block], lines: list[str]) -> list[Block]:
    code = []
    for block in blocks:
        previous = code[-1] if code else None
        adjacent = previous is not None and _only_blank_between(lines, previous, block)
        if block.lang in ("", "text") and adjacent and previous.lang == "python" and previous.output is None:
            previous.output = block
        else:
            code.append(block)
    return code


def _only_blank_between(lines: list[str], first: Block, second: Block) -> bool:
    gap = lines[first.start + len(first.lines) + 1 : second.start - 1]
    return all(not line.strip() for line in gap)


def run_python(block: Block, namespace: dict) -> str:
    """Execute one Python block in ``namespace``; return what it printed."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block.text, f"<block at line {block.start}>", "exec"), namespace)  # noqa: S102
    return out.getvalue()


def run_console(block: Block, cwd: Path) -> tuple[str, str]:
    """Run every ``$ `` command of a console block; return (commands' output, pasted output)."""
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    printed, pasted = [], []
    for line in block.lines:
        if line.startswith("$ "):
            proc = subprocess.run(line[2:], shell=True, cwd=cwd, env=env, capture_output=True, text=True)
            if proc.returncode != 0:
                raise AssertionError(f"line {block.start}: {line[2:]!r} failed ({proc.returncode}):\n{proc.stderr}")
            printed.append(proc.stdout.rstrip("\n"))
        else:
            pasted.append(line)
    return "\n".join(p for p in printed if p), "\n".join(pasted)


def _words(text: str) -> list[str]:
    return " ".join(text.split()).split(" ") if text.strip() else []


def _same_token(expected: str, actual: str, rtol: float) -> bool:
    e_parts, a_parts = NUMBER.split(expected), NUMBER.split(actual)
    e_nums, a_nums = NUMBER.findall(expected), NUMBER.findall(actual)
    if e_parts != a_parts or len(e_nums) != len(a_nums):
        return False
    return all(
        math.isclose(float(e), float(a), rel_tol=rtol, abs_tol=1e-12) for e, a in zip(e_nums, a_nums, strict=True)
    )


def _match_line(expected: str, actual: str, rtol: float) -> bool:
    if "..." in expected:
        pattern = ".*".join(re.escape(" ".join(p.split())) for p in expected.split("..."))
        return re.fullmatch(pattern, " ".join(actual.split())) is not None
    e_words, a_words = _words(expected), _words(actual)
    return len(e_words) == len(a_words) and all(_same_token(e, a, rtol) for e, a in zip(e_words, a_words, strict=True))


def compare(expected: str, actual: str, rtol: float) -> str | None:
    """None if ``actual`` matches the pasted ``expected`` output, else a message saying where not."""
    e_lines = [line for line in expected.splitlines() if line.strip()]
    a_lines = [line for line in actual.splitlines() if line.strip()]
    if len(e_lines) != len(a_lines):
        return f"{len(a_lines)} output lines, {len(e_lines)} pasted:\n{actual}"
    for e, a in zip(e_lines, a_lines, strict=True):
        if not _match_line(e, a, rtol):
            return f"pasted:  {e}\nprinted: {a}"
    return None


def document_outputs(path: Path, workdir: Path) -> list[tuple[Block, Block | None, str]]:
    """Run every block of one document: [(code block, pasted output block, printed text)]."""
    namespace: dict = {"__name__": "__snippet__"}
    if not (workdir / "docs").exists():  # snippets read shipped data by its repo path (docs/data/...)
        (workdir / "docs").symlink_to(ROOT / "docs", target_is_directory=True)
    results = []
    for block in parse(path.read_text(encoding="utf-8")):
        if "skip" in block.options:
            continue
        if block.lang == "python":
            results.append((block, block.output, run_python(block, namespace)))
        elif block.lang == "console":
            printed, _ = run_console(block, workdir)
            results.append((block, block, printed))
    return results


def documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _update(path: Path, workdir: Path) -> None:
    lines = path.read_text(encoding="utf-8").splitlines()
    for block, pasted, printed in reversed(document_outputs(path, workdir)):
        if pasted is None:
            continue
        if block.lang == "console":
            new = [line for line in block.lines if line.startswith("$ ")] + printed.splitlines()
        else:
            new = printed.rstrip("\n").splitlines()
        lines[pasted.start : pasted.start + len(pasted.lines)] = new
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    import tempfile

    if sys.argv[1:2] != ["--update"]:
        sys.exit("usage: python tests/docs/snippets.py --update FILE...")
    for path in [Path(name).resolve() for name in sys.argv[2:]]:  # (before leaving the current folder)
        with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
            _update(path, Path(tmp))
