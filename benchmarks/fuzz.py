"""Fuzz bondsim with random networks from every domain and print the outcome counts.

    python benchmarks/fuzz.py [N=10000] [--first 0] [--workers 2] [--timeout 60] [--log fuzz.jsonl]
                              [--equilibrium]

Seeds ``first .. first + N - 1`` (tests/fuzz_networks.py) run in long-lived worker processes, each
taking many seeds in turn, so sympy's caches stay warm.  A worker over the time limit on a seed
(CPU time, by psutil: a nice'd run on a busy machine must not count waiting as hanging; or ten
limits of wall clock) is killed and replaced and the seed counts as a hang; a worker that dies (a signal, an exit) is
replaced and the seed counts as untyped.  Outcomes: ok, typed (a BondsimError), untyped (any
other exception), nan (a result holding NaN/Inf) and hang.  Goal: 0 untyped, 0 nan, 0 hang.

With ``--log FILE`` every outcome is appended to FILE as one JSON line (seed, outcome, error type,
first line of the message, seconds) the moment it is known; a rerun with the same log skips the
seeds already there, so an interrupted run resumes.  The summary is printed from the log.  The
workers' own stdout/stderr (solver warnings) go to FILE.out.  ``--equilibrium``: every example
starts from static equilibrium (``simulate(..., equilibrium=True)``; give it its own log).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import importlib.util
import json
import multiprocessing
import os
import sys
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path

try:  # CPU time of a worker: on a shared machine a nice'd worker's wall clock says little
    import psutil
except ImportError:  # pragma: no cover - then the wall clock
    psutil = None

RECYCLE_AFTER = 500  # seeds per worker before a fresh one replaces it (bounds memory growth)
WALL_FACTOR = 10.0  # a seed also hangs after this many time limits of wall clock (a worker starved of CPU)


def _load_generator():
    # by file path: putting tests/ on sys.path would let tests/bondsim shadow the package
    path = Path(__file__).resolve().parents[1] / "tests" / "fuzz_networks.py"
    spec = importlib.util.spec_from_file_location("fuzz_networks", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_networks"] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


fuzz_networks = _load_generator()


def _serve(conn: Connection, output: str | None, equilibrium: bool) -> None:
    """Worker process body: run every seed received, send back its record, until told to stop."""
    if output is not None:
        sink = os.open(output, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        os.dup2(sink, 1)
        os.dup2(sink, 2)
    while (seed := conn.recv()) is not None:
        began = time.perf_counter()
        try:
            record = fuzz_networks.outcome(seed, equilibrium)
        except BaseException as exc:  # noqa: BLE001 - reported as a defect, never lost
            record = {"outcome": "untyped", "error": type(exc).__name__, "message": str(exc).partition("\n")[0]}
        record.update(seed=seed, seconds=round(time.perf_counter() - began, 3))
        conn.send(record)


@dataclass
class Worker:
    """One long-lived worker process and the seed it is busy with (None when idle)."""

    process: multiprocessing.process.BaseProcess
    conn: Connection
    seed: int | None = None
    began: float = 0.0
    cpu_began: float = 0.0
    done: int = 0

    @classmethod
    def start(cls, context, output: str | None, equilibrium: bool = False) -> Worker:
        parent, child = context.Pipe(duplex=True)
        process = context.Process(target=_serve, args=(child, output, equilibrium), daemon=True)
        process.start()
        child.close()
        return cls(process, parent)

    def cpu_seconds(self) -> float:
        """CPU time [s] the worker process has used (its wall-clock age where psutil is missing)."""
        try:
            times = psutil.Process(self.process.pid).cpu_times()
        except (AttributeError, psutil.Error):  # (AttributeError: psutil is None)
            return time.perf_counter()
        return times.user + times.system

    def give(self, seed: int) -> None:
        self.seed, self.began, self.cpu_began = seed, time.perf_counter(), self.cpu_seconds()
        with contextlib.suppress(OSError):  # died while idle: its pipe's end-of-file reports it
            self.conn.send(seed)

    def stop(self) -> None:
        with contextlib.suppress(OSError):
            self.conn.send(None)
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()


class Pool:
    """``workers`` worker processes fed one seed at a time; a killed or dead one is replaced."""

    def __init__(self, workers: int, timeout: float, output: str | None, equilibrium: bool = False) -> None:
        self.context = multiprocessing.get_context("fork")
        self.timeout, self.output, self.equilibrium = timeout, output, equilibrium
        self.workers = [self._fresh() for _ in range(workers)]

    def _fresh(self) -> Worker:
        return Worker.start(self.context, self.output, self.equilibrium)

    def _replace(self, worker: Worker) -> None:
        if worker.process.is_alive():
            worker.process.kill()  # only this worker's own process
        worker.process.join()
        self.workers[self.workers.index(worker)] = self._fresh()

    def _finished(self, worker: Worker) -> dict:
        """The record of the worker's seed once its answer (or its death) arrived."""
        seed = worker.seed
        try:
            record = worker.conn.recv()
        except (EOFError, OSError):
            worker.process.join()
            code = worker.process.exitcode
            record = {"seed": seed, "outcome": "untyped", "error": "WorkerDied", "message": f"exit code {code}"}
            self._replace(worker)
            return record
        worker.seed, worker.done = None, worker.done + 1
        if worker.done >= RECYCLE_AFTER:
            worker.stop()
            self.workers[self.workers.index(worker)] = self._fresh()
        return record

    def _overdue(self, now: float) -> list[dict]:
        records = []
        for worker in list(self.workers):
            if worker.seed is None:
                continue
            cpu, wall = worker.cpu_seconds() - worker.cpu_began, now - worker.began
            if cpu > self.timeout or wall > WALL_FACTOR * self.timeout:
                message = f"over {self.timeout:.0f} s of CPU time ({cpu:.0f} s CPU, {wall:.0f} s wall clock)"
                records.append({"seed": worker.seed, "outcome": "hang", "error": "", "message": message})
                records[-1]["seconds"] = round(wall, 3)
                self._replace(worker)
        return records

    def run(self, seeds: list[int]):
        """Yield the record of every seed as it finishes (in completion order)."""
        pending = list(reversed(seeds))
        while True:
            for worker in self.workers:
                if worker.seed is None and pending:
                    worker.give(pending.pop())
            busy = [w for w in self.workers if w.seed is not None]
            if not busy:
                return
            ready = wait([w.conn for w in busy], timeout=1.0)
            for worker in [w for w in busy if w.conn in ready]:
                yield self._finished(worker)
            yield from self._overdue(time.perf_counter())

    def close(self) -> None:
        for worker in self.workers:
            worker.stop()


def read_log(path: Path | None) -> dict[int, dict]:
    """The records already in the log, by seed (a torn last line from a killed run is skipped)."""
    records: dict[int, dict] = {}
    if path is None or not path.exists():
        return records
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        records[int(record["seed"])] = record
    return records


def _open_log(path: Path | None):
    """The log opened for appending, a torn last line (from a killed run) closed off first."""
    if path is None:
        return None
    torn = path.exists() and path.stat().st_size > 0 and not path.read_bytes().endswith(b"\n")
    log = path.open("a", encoding="utf-8")
    if torn:
        log.write("\n")
    return log


def summarise(records: dict[int, dict], seeds: list[int], elapsed: float) -> bool:
    """Print the outcome counts of ``seeds`` (those in ``records``); True when the goal is met."""
    done = [records[s] for s in seeds if s in records]
    counts = collections.Counter(r["outcome"] for r in done)
    print(
        f"{len(done)} of {len(seeds)} examples done (this run {elapsed:.0f} s): "
        + ", ".join(f"{k} {counts[k]}" for k in ("ok", "typed", "untyped", "nan", "hang"))
    )
    typed = collections.Counter(r["error"] for r in done if r["outcome"] == "typed")
    print("  typed: " + ", ".join(f"{name} {n}" for name, n in typed.most_common()))
    defects = [r for r in done if r["outcome"] in ("untyped", "nan", "hang")]
    for r in defects[:40]:
        print(f"  seed {r['seed']}: {r['outcome']} {r['error']}: {r['message']}")
    goal = len(done) == len(seeds) and not defects
    print(f"goal (0 untyped, 0 nan, 0 hang): {'met' if goal else 'NOT met'}")
    return goal


def _run_logged(pool: Pool, todo: list[int], records: dict[int, dict], path: Path | None) -> None:
    """Run the seeds ``todo``, each record into ``records`` and appended to the log at once."""
    log = _open_log(path)
    try:
        for record in pool.run(todo):
            records[record["seed"]] = record
            if log is not None:
                log.write(json.dumps(record) + "\n")
                log.flush()
    finally:
        pool.close()
        if log is not None:
            log.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("n", nargs="?", type=int, default=10000)
    parser.add_argument("--first", type=int, default=0, help="first seed")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per example before it counts as a hang")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--equilibrium", action="store_true", help="every example starts from static equilibrium")
    parser.add_argument("--log", type=Path, help="JSON-lines record of every outcome; seeds already in it are skipped")
    args = parser.parse_args()
    seeds = list(range(args.first, args.first + args.n))
    records = read_log(args.log)
    todo = [s for s in seeds if s not in records]
    output = str(args.log) + ".out" if args.log is not None else None
    start = time.perf_counter()
    if todo:
        pool = Pool(min(args.workers, len(todo)), args.timeout, output, args.equilibrium)
        _run_logged(pool, todo, records, args.log)
    goal = summarise(records, seeds, time.perf_counter() - start)
    sys.exit(0 if goal else 1)


if __name__ == "__main__":
    main()
