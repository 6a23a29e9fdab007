"""Fuzz bondsim with random networks from every domain and print the outcome counts.

    python benchmarks/fuzz.py [N=10000] [--timeout 60]

Each example (tests/fuzz_networks.py) is built, compiled and simulated in its own worker process,
killed when over the time limit; outcomes: ok, typed (a BondsimError), untyped (any other exception), nan (a
result holding NaN/Inf) and hang (over the time limit). Goal: 0 untyped, 0 nan, 0 hang.
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import multiprocessing
import sys
import time
from pathlib import Path


def _load_generator():
    # by file path: putting tests/ on sys.path would let tests/bondsim shadow the package
    path = Path(__file__).resolve().parents[1] / "tests" / "fuzz_networks.py"
    spec = importlib.util.spec_from_file_location("fuzz_networks", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_networks"] = module  # worker processes unpickle its functions by name
    spec.loader.exec_module(module)
    return module


fuzz_networks = _load_generator()


def _work(seed: int, conn) -> None:
    """Worker process body: run one example and send its outcome back."""
    try:
        conn.send(fuzz_networks.example(seed))
    except BaseException as exc:  # noqa: BLE001 - reported as a defect, never lost
        conn.send(("untyped", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def _start(context, seed: int) -> tuple:
    receive, send = context.Pipe(duplex=False)
    process = context.Process(target=_work, args=(seed, send), daemon=True)
    process.start()
    send.close()
    return process, receive, time.perf_counter()


def _collect(process, receive, began: float, timeout: float) -> tuple[str, str] | None:
    """The outcome of a finished example, ("hang", ...) if over the time limit, else None."""
    if receive.poll():
        try:
            outcome = receive.recv()
        except EOFError:
            outcome = ("untyped", f"worker died with exit code {process.exitcode}")
        process.join()
        return outcome
    if not process.is_alive():
        process.join()
        return "untyped", f"worker died with exit code {process.exitcode}"
    if time.perf_counter() - began > timeout:
        process.kill()  # only this example's own process
        process.join()
        return "hang", f"over {timeout:.0f} s"
    return None


def run_examples(seeds: list[int], workers: int, timeout: float) -> dict[int, tuple[str, str]]:
    """Outcome of every seed, each in its own (forked) process, killed when over the time limit."""
    context = multiprocessing.get_context("fork")
    pending, running, outcomes = list(reversed(seeds)), {}, {}
    while pending or running:
        while pending and len(running) < workers:
            seed = pending.pop()
            running[seed] = _start(context, seed)
        for seed, (process, receive, began) in list(running.items()):
            outcome = _collect(process, receive, began, timeout)
            if outcome is not None:
                outcomes[seed] = outcome
                del running[seed]
        time.sleep(0.01)
    return outcomes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("n", nargs="?", type=int, default=10000)
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per example before it counts as a hang")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--first", type=int, default=0, help="first seed")
    args = parser.parse_args()
    start = time.perf_counter()
    seeds = list(range(args.first, args.first + args.n))
    outcomes = run_examples(seeds, args.workers, args.timeout)
    elapsed = time.perf_counter() - start
    counts = collections.Counter(outcome for outcome, _ in outcomes.values())
    print(
        f"{args.n} examples in {elapsed:.0f} s: "
        + ", ".join(f"{k} {counts[k]}" for k in ("ok", "typed", "untyped", "nan", "hang"))
    )
    typed = collections.Counter(detail for outcome, detail in outcomes.values() if outcome == "typed")
    print("  typed: " + ", ".join(f"{name} {n}" for name, n in typed.most_common()))
    defects = [
        f"seed {seed}: {outcome} {detail.splitlines()[0] if detail else ''}"
        for seed, (outcome, detail) in sorted(outcomes.items())
        if outcome in ("untyped", "nan", "hang")
    ]
    for line in defects[:40]:
        print("  " + line)
    goal = counts["untyped"] == counts["nan"] == counts["hang"] == 0
    print(f"goal (0 untyped, 0 nan, 0 hang): {'met' if goal else 'NOT met'}")


if __name__ == "__main__":
    main()
