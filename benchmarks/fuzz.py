"""Fuzz bondsim with random networks from every domain and print the outcome counts.

    python benchmarks/fuzz.py [N=10000] [--timeout 60]

Each example (tests/fuzz_networks.py) is built, compiled and simulated in a worker process
with a time limit; outcomes: ok, typed (a BondsimError), untyped (any other exception), nan (a
result holding NaN/Inf) and hang (over the time limit). Goal: 0 untyped, 0 nan, 0 hang.
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import sys
import time
from concurrent.futures import ProcessPoolExecutor, TimeoutError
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("n", nargs="?", type=int, default=10000)
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per example before it counts as a hang")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    counts: collections.Counter = collections.Counter()
    defects: list[str] = []
    start = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        futures = {seed: pool.submit(fuzz_networks.example, seed) for seed in range(args.n)}
        for seed, future in futures.items():
            try:
                outcome, detail = future.result(timeout=args.timeout)
            except TimeoutError:
                outcome, detail = "hang", ""
            counts[outcome] += 1
            if outcome in ("untyped", "nan", "hang"):
                defects.append(f"seed {seed}: {outcome} {detail.splitlines()[0] if detail else ''}")
    elapsed = time.perf_counter() - start
    print(
        f"{args.n} examples in {elapsed:.0f} s: "
        + ", ".join(f"{k} {counts[k]}" for k in ("ok", "typed", "untyped", "nan", "hang"))
    )
    for line in defects[:40]:
        print("  " + line)
    goal = counts["untyped"] == counts["nan"] == counts["hang"] == 0
    print(f"goal (0 untyped, 0 nan, 0 hang): {'met' if goal else 'NOT met'}")


if __name__ == "__main__":
    main()
