"""Regenerate the EOS study's figures and tables in docs/ from one `bondsim study eos` run.

    python scripts/regenerate_study_docs.py [--strut NAME]

Writes docs/figures/study/ (figures, eos_table.*, eos_deviation.csv) and replaces, in
docs/tutorial-eos-study.md, the blocks between ``<!-- study:log -->`` / ``<!-- study:table -->``
and their ``<!-- /study:... -->`` end markers with the run's progress log and its tables. The
prose around them quotes numbers from the table and is revised by hand after a run.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs"


def splice(text: str, name: str, body: str) -> str:
    """``text`` with the block between ``<!-- study:NAME -->`` and ``<!-- /study:NAME -->`` replaced."""
    pattern = re.compile(rf"(<!-- study:{name} -->\n).*?(<!-- /study:{name} -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"docs/tutorial-eos-study.md has no <!-- study:{name} --> ... <!-- /study:{name} --> block")
    return pattern.sub(lambda m: m.group(1) + body + m.group(2), text)


def main() -> None:
    from bondsim.models.study import run_study

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strut", default=None, help="strut TOML path or shipped name (default: the study's)")
    args = ap.parse_args()
    out = DOCS / "figures" / "study"
    log: list[str] = []
    kwargs = {} if args.strut is None else {"strut": args.strut}
    with contextlib.redirect_stdout(io.StringIO()):  # the table is read back from eos_table.md
        run_study(out, progress=log.append, **kwargs)
    log[-1] = re.sub(r"done: .*", "done: docs/figures/study/", log[-1])
    tutorial = DOCS / "tutorial-eos-study.md"
    text = splice(tutorial.read_text(), "log", "```\n" + "\n".join(log) + "\n```\n")
    text = splice(text, "table", (out / "eos_table.md").read_text())
    tutorial.write_text(text)
    print("\n".join(log))
    print((out / "eos_table.md").read_text())


if __name__ == "__main__":
    main()
