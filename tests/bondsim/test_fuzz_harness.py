"""The fuzz harness (benchmarks/fuzz.py): long-lived workers, a hang or a dead worker recorded
against its seed and replaced, a JSON-lines log that a rerun resumes from."""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def harness():
    spec = importlib.util.spec_from_file_location("fuzz_harness", ROOT / "benchmarks" / "fuzz.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_harness"] = module
    spec.loader.exec_module(module)
    return module


def _scripted(seed: int, equilibrium: bool = False) -> dict:
    """Seed 3 hangs (spinning: the limit is CPU time), seed 5 kills its worker, seed 7 raises; the
    others report their worker's pid."""
    while seed == 3:
        pass
    if seed == 5:
        os._exit(9)
    if seed == 7:
        raise KeyError("boom")
    return {"outcome": "ok", "error": "", "message": str(os.getpid()), "detail": ""}


def test_hang_and_death_are_recorded_and_their_workers_replaced(harness, monkeypatch):
    monkeypatch.setattr(harness.fuzz_networks, "outcome", _scripted)  # forked workers inherit it
    pool = harness.Pool(workers=2, timeout=1.0, output=None)
    try:
        records = {r["seed"]: r for r in pool.run(list(range(12)))}
    finally:
        pool.close()
    assert sorted(records) == list(range(12))
    assert records[3]["outcome"] == "hang"
    assert (records[5]["outcome"], records[5]["error"], records[5]["message"]) == (
        "untyped",
        "WorkerDied",
        "exit code 9",
    )
    assert (records[7]["outcome"], records[7]["error"], records[7]["message"]) == ("untyped", "KeyError", "'boom'")
    pids = {r["message"] for s, r in records.items() if s not in (3, 5, 7)}
    assert len(pids) < 9  # workers are reused across seeds, not forked per example


def test_a_rerun_with_the_log_skips_the_seeds_done(harness, monkeypatch, tmp_path):
    log = tmp_path / "fuzz.jsonl"
    done = {"seed": 0, "outcome": "typed", "error": "ParameterError", "message": "m", "seconds": 0.1}
    log.write_text(json.dumps(done) + "\n" + '{"seed": 1, "outc', encoding="utf-8")  # torn last line
    asked = []

    def outcome(seed: int, equilibrium: bool = False) -> dict:
        asked.append(seed)
        return {"outcome": "ok", "error": "", "message": "", "detail": ""}

    monkeypatch.setattr(harness.fuzz_networks, "outcome", outcome)
    monkeypatch.setattr(sys, "argv", ["fuzz.py", "3", "--workers", "1", "--log", str(log)])
    with pytest.raises(SystemExit) as stop:
        harness.main()
    assert stop.value.code == 0
    records = harness.read_log(log)
    assert [records[s]["outcome"] for s in range(3)] == ["typed", "ok", "ok"]
    assert records[0] == done  # kept, not rerun
