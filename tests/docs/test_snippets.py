"""Every Python block and shell command in README.md and docs/ runs, and prints what is pasted."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import snippets  # noqa: E402

matplotlib.use("Agg")


@pytest.mark.parametrize("path", snippets.documents(), ids=lambda p: p.name)
def test_document_runs_and_prints_what_is_pasted(path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for block, pasted, printed in snippets.document_outputs(path, tmp_path):
        if pasted is None:
            continue
        expected = "\n".join(pasted.lines) if block.lang == "python" else snippets.run_console(block, tmp_path)[1]
        rtol = float(block.options.get("rtol", snippets.DEFAULT_RTOL))
        problem = snippets.compare(expected, printed, rtol)
        assert problem is None, f"{path.name} line {block.start}: {problem}"


def test_comparison_catches_a_stale_number_and_accepts_timings():
    assert snippets.compare("stroke 0.411469 m", "stroke 0.411224 m", 1e-4) is not None
    assert snippets.compare("stroke 0.411224 m", "stroke 0.4112241 m", 1e-4) is None
    assert snippets.compare("46 algebraics", "51 algebraics", 1e-4) is not None
    assert snippets.compare("[ ... s] done", "[ 20.3 s] done", 1e-4) is None
    assert snippets.compare("a\nb", "a", 1e-4) is not None


def test_parser_pairs_code_with_its_output_and_honours_skip():
    text = "```python\nprint(1)\n```\n\n```\n1\n```\n<!-- snippet: skip -->\n```python\nexcerpt\n```\n"
    blocks = snippets.parse(text)
    assert [b.lang for b in blocks] == ["python", "python"]
    assert blocks[0].output is not None and blocks[0].output.lines == ["1"]
    assert "skip" in blocks[1].options
