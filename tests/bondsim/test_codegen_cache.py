"""Integrity of the code cache: a damaged entry (truncated, zeroed, edited or
swapped files, or files missing) is discarded and rebuilt with one warning and
gives the same numbers as a fresh compile — never a crash, never a stale
result.  Every damaged cache is read in a subprocess, where a crash (bus error,
segfault) would show as a failed run instead of killing pytest."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import bondsim.codegen.build as build
from bondsim import cli
from bondsim.codegen import cache

SCRIPT = r"""
import json, sys, warnings
warnings.simplefilter("always")
import bondsim as bs
from bondsim.components import Damper, Fixed, Mass, Spring

def model(name):
    s = bs.System(name)
    f, k, m = s.add(Fixed("f")), s.add(Spring("k", k=4e4)), s.add(Mass("m", m=10.0))
    if name == "msd":  # with a damper; "ms": without
        d = s.add(Damper("d", d=200.0))
        s.connect(f.flange, d.flange_a)
        s.connect(m.flange, d.flange_b)
    s.connect(f.flange, k.flange_a)
    s.connect(k.flange_b, m.flange)
    return s.compile()

out = {}
with warnings.catch_warnings(record=True) as caught:
    for name in sys.argv[1:]:
        m = model(name)
        res = m.simulate(0.2, initial={"m.s": 0.01}, rtol=1e-10, atol=1e-12)
        out[name] = {"cached": m.code.from_cache, "s": list(res["m.s"][-3:]), "native": m.code.native is not None}
out["warnings"] = [str(w.message) for w in caught if "bondsim" in str(w.message)]
print(json.dumps(out))
"""

needs_cc = pytest.mark.skipif(build.compiler() is None, reason="no C compiler (or cffi) on this machine")


def _run(env: dict, *models: str) -> dict:
    done = subprocess.run([sys.executable, "-c", SCRIPT, *models], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]  # a crash (SIGBUS, SIGSEGV) fails here
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def template(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, str, str]:
    """A cache holding two models (with and without damper), their fresh results
    and the names of their entries."""
    folder = tmp_path_factory.mktemp("template") / "cache"
    env = {**os.environ, "BONDSIM_CACHE": str(folder)}
    fresh = _run(env, "msd")
    (msd,) = [e.name for e in folder.glob("*.json")]
    (structure,) = [e.name for e in folder.glob("*.compiled")]  # the structure a warm compile reads first
    assert _run(env, "ms")["ms"]["cached"] is False
    (ms,) = [e.name for e in folder.glob("*.json") if e.name != msd]
    assert fresh["msd"]["cached"] is False and fresh["msd"]["native"] is True
    return folder, fresh, msd, ms, structure


def _copy(template: tuple, tmp_path: Path) -> tuple[dict, Path, Path, Path]:
    folder = tmp_path / "cache"
    shutil.copytree(template[0], folder)
    env = {**os.environ, "BONDSIM_CACHE": str(folder)}
    return env, folder / template[2], folder / template[3], folder / template[4]


def _truncate(entry: Path, other: Path, structure: Path) -> None:
    so = entry.with_suffix(".so")
    so.write_bytes(so.read_bytes()[:1000])


def _zero(entry: Path, other: Path, structure: Path) -> None:
    so = entry.with_suffix(".so")
    so.write_bytes(bytes(so.stat().st_size))


def _swap(entry: Path, other: Path, structure: Path) -> None:
    shutil.copy(other.with_suffix(".so"), entry.with_suffix(".so"))


def _remove_library(entry: Path, other: Path, structure: Path) -> None:
    entry.with_suffix(".so").unlink()


def _edit_source(entry: Path, other: Path, structure: Path) -> None:
    data = json.loads(entry.read_text())
    data["source"] = data["source"].replace("out[1] = ", "out[1] = 2.0*", 1)  # a wrong rhs, same hash field
    entry.write_text(json.dumps(data))


def _truncate_entry(entry: Path, other: Path, structure: Path) -> None:
    entry.write_bytes(entry.read_bytes()[:100])


def _zero_entry(entry: Path, other: Path, structure: Path) -> None:
    entry.write_bytes(bytes(entry.stat().st_size))


def _truncate_structure(entry: Path, other: Path, structure: Path) -> None:
    structure.write_bytes(structure.read_bytes()[:200])


def _edit_structure(entry: Path, other: Path, structure: Path) -> None:
    data = bytearray(structure.read_bytes())
    data[-10] ^= 0xFF  # one flipped byte in the pickled structure
    structure.write_bytes(bytes(data))


@needs_cc
@pytest.mark.parametrize(
    "damage",
    [
        _truncate,
        _zero,
        _swap,
        _remove_library,
        _edit_source,
        _truncate_entry,
        _zero_entry,
        _truncate_structure,
        _edit_structure,
    ],
)
def test_a_damaged_entry_is_rebuilt_with_one_warning(template, tmp_path, damage):
    env, entry, other, structure = _copy(template, tmp_path)
    damage(entry, other, structure)
    damaged = _run(env, "msd")
    assert len(damaged["warnings"]) == 1 and "damaged code cache entry" in damaged["warnings"][0]
    first = damaged["msd"]
    assert first["native"] is True
    assert first["s"] == template[1]["msd"]["s"]  # bit-identical to the fresh compile: nothing stale
    assert first["cached"] is (damage in (_truncate_structure, _edit_structure))  # (the code itself was intact)


@needs_cc
def test_a_rebuilt_entry_serves_the_next_process_silently(template, tmp_path):
    env, entry, other, structure = _copy(template, tmp_path)
    _truncate(entry, other, structure)
    assert len(_run(env, "msd")["warnings"]) == 1
    healed = _run(env, "msd")
    assert healed["msd"]["cached"] is True and healed["warnings"] == []
    assert healed["msd"]["s"] == template[1]["msd"]["s"]


def test_cache_folder_is_private_and_reported(tmp_path, monkeypatch):
    folder = tmp_path / "new" / "cache"
    monkeypatch.setenv("BONDSIM_CACHE", str(folder))
    cache.store_text("probe", "text")
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    assert cache.load_text("probe") == "text"
    (folder / "user-file.txt").write_text("not ours")
    info = cache.cache_info()
    assert info["path"] == str(folder) and info["enabled"] and info["files"] == 1
    assert cache.clear_cache() == 1
    assert cache.cache_info()["files"] == 0
    assert (folder / "user-file.txt").exists()  # clear removes bondsim's files only


def test_cache_location_defaults_to_the_user_cache_folder(monkeypatch):
    import platformdirs

    monkeypatch.delenv("BONDSIM_CACHE", raising=False)
    assert cache.cache_dir() == Path(platformdirs.user_cache_dir("bondsim"))
    monkeypatch.setenv("BONDSIM_CACHE", "off")
    assert cache.cache_dir() is None and cache.cache_info()["enabled"] is False


def test_cache_cli(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("BONDSIM_CACHE", str(tmp_path / "c"))
    cache.store_text("probe", "text")
    cli.main(["cache", "info"])
    assert str(tmp_path / "c") in capsys.readouterr().out
    cli.main(["cache", "clear"])
    assert "removed 1" in capsys.readouterr().out
    assert cache.load_text("probe") is None


def test_cache_off_leaves_no_temporary_folders(tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = _run({**os.environ, "BONDSIM_CACHE": "off", "TMPDIR": str(tmp)}, "msd")
    assert out["msd"]["cached"] is False and out["msd"]["native"] is (build.compiler() is not None)
    assert list(tmp.iterdir()) == []


def test_without_a_compiler_one_warning_per_process(tmp_path):
    env = {**os.environ, "BONDSIM_CACHE": str(tmp_path / "c"), "CC": "no-such-compiler", "PATH": str(tmp_path)}
    out = _run(env, "msd", "ms")
    assert out["msd"]["native"] is False and out["ms"]["native"] is False
    assert len(out["warnings"]) == 1 and "Python code" in out["warnings"][0]


def test_no_cache_key_is_computed_with_the_cache_off(monkeypatch):
    """The keys (tree, flat model, code) serve look-ups in the cache only: with the cache
    off none is computed, and the model still runs (a mass on a spring: x = x0 cos(ωt))."""
    import math

    from bondsim.components import Fixed, Mass, Spring

    import bondsim as bs
    from bondsim.codegen import reduced_cache, tree_cache

    def refused(*args, **kwargs):
        raise AssertionError("a cache key was computed with the cache off")

    monkeypatch.setenv("BONDSIM_CACHE", "off")
    for module, name in ((tree_cache, "tree_key"), (reduced_cache, "flat_key"), (cache, "model_key")):
        monkeypatch.setattr(module, name, refused)
    s = bs.System("keyless")
    f, k, m = s.add(Fixed("f")), s.add(Spring("k", k=4e4)), s.add(Mass("m", m=10.0))
    s.connect(f.flange, k.flange_a)
    s.connect(k.flange_b, m.flange)
    model = s.compile()
    assert model.code.key == ""
    res = model.simulate(0.1, initial={"m.s": 0.01}, rtol=1e-10, atol=1e-12)
    assert res["m.s"][-1] == pytest.approx(0.01 * math.cos(math.sqrt(4e4 / 10.0) * 0.1), rel=1e-6)
