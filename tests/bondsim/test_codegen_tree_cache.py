"""The compile cache keyed by the component tree (bondsim.codegen.tree_cache): a warm
compile in a fresh process skips flattening, the structural passes and code generation
and gives bit-identical results; a changed parameter, structure, component source or
compile option gives another key; what the key cannot describe is not cached."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bondsim.components import Damper, Fixed, Mass, Spring

import bondsim as bs
from bondsim.codegen import tree_cache

SCRIPT = r"""
import json, sys
import bondsim as bs
from bondsim.components import Damper, Fixed, Mass, Spring

s = bs.System("msd")
f, k, m, d = s.add(Fixed("f")), s.add(Spring("k", k=4e4)), s.add(Mass("m", m=10.0)), s.add(Damper("d", d=200.0))
s.connect(f.flange, k.flange_a, d.flange_a)
s.connect(k.flange_b, d.flange_b, m.flange)
model = s.compile()
res = model.simulate(0.2, initial={"m.s": 0.01}, rtol=1e-10, atol=1e-12, output=50)
print(json.dumps({
    "tree": model.tree_from_cache, "code": model.code.from_cache, "stages": sorted(s.timings),
    "s": res["m.s"].tolist(), "f": res["k.f"].tolist(), "states": model.states,
    "sequence": [str(item) for item in model.reduced.sequence],
    "observables": {str(k): str(v) for k, v in model.reduced.observables.items()},
    "equations": [str(eq) for eq in model.flat.equations],
}))
"""


def _run(env: dict) -> dict:
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_warm_compile_in_a_fresh_process_skips_the_pipeline_and_gives_identical_results(tmp_path):
    env = {**os.environ, "BONDSIM_CACHE": str(tmp_path / "cache")}
    cold = _run(env)
    assert cold["tree"] is False and cold["code"] is False
    assert len(list((tmp_path / "cache").glob("*.compiled"))) == 1
    warm = _run(env)
    assert warm["tree"] is True and warm["code"] is True
    assert "flatten" not in warm["stages"] and "flatten" in cold["stages"]  # nothing was flattened
    for name in ("s", "f", "states", "sequence", "observables", "equations"):
        assert warm[name] == cold[name], name  # bit-identical time series, the same structure


def _msd(k: float = 4e4, damper: bool = True) -> bs.System:
    s = bs.System("msd")
    f, spring, m = s.add(Fixed("f")), s.add(Spring("k", k=k)), s.add(Mass("m", m=10.0))
    s.connect(f.flange, spring.flange_a)
    s.connect(spring.flange_b, m.flange)
    if damper:
        d = s.add(Damper("d", d=200.0))
        s.connect(f.flange, d.flange_a)
        s.connect(d.flange_b, m.flange)
    return s


def test_the_key_is_stable_and_changes_with_parameters_structure_and_options():
    key = tree_cache.tree_key(_msd(), {"check_units": True})
    assert key is not None and key == tree_cache.tree_key(_msd(), {"check_units": True})
    others = [
        tree_cache.tree_key(_msd(k=5e4), {"check_units": True}),  # a parameter value
        tree_cache.tree_key(_msd(damper=False), {"check_units": True}),  # the structure
        tree_cache.tree_key(_msd(), {"check_units": False}),  # a compile option
    ]
    assert len({key, *others}) == 4


COMPONENT = '''
from bondsim.component import Equation
from bondsim.components.mechanical import PartialCompliant


class Stiff(PartialCompliant):
    """A linear spring written for this test: f = FACTOR·k·x.

    Parameters
    ----------
    k [N/m]: stiffness

    Variables
    ---------
    x [m]: relative position s_b − s_a
    f [N]: spring force on flange_b

    Ports
    -----
    flange_a (Translational): flange a
    flange_b (Translational): flange b
    """

    def __init__(self, name, k=4e4):
        super().__init__(name)
        self.k = self.parameter("k", k, "N/m", "stiffness")

    def equations(self):
        return [*super().equations(), Equation(self.f, FACTOR * self.k * self.x)]
'''


def _user_system(folder: Path, factor: str) -> bs.System:
    """A system with a component class from a module file of its own (``FACTOR`` in its source)."""
    path = folder / "user_stiff.py"
    path.write_text(f"FACTOR = {factor}\n" + COMPONENT)
    stamp = time.time_ns() + len(factor) * 10**9  # a distinct modification time for each version
    os.utime(path, ns=(stamp, stamp))
    spec = importlib.util.spec_from_file_location("user_stiff", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["user_stiff"] = module
    spec.loader.exec_module(module)
    s = bs.System("user")
    f, k, m = s.add(Fixed("f")), s.add(module.Stiff("k")), s.add(Mass("m", m=10.0))
    s.connect(f.flange, k.flange_a)
    s.connect(k.flange_b, m.flange)
    return s


def test_an_edited_component_source_gives_another_key_and_its_own_results(tmp_path, monkeypatch):
    monkeypatch.setenv("BONDSIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setitem(sys.modules, "user_stiff", None)
    first = _user_system(tmp_path, "1.0")
    key = tree_cache.tree_key(first, {"check_units": True})
    model = first.compile()
    assert key is not None and not model.tree_from_cache
    again = _user_system(tmp_path, "1.0")
    assert tree_cache.tree_key(again, {"check_units": True}) == key and again.compile().tree_from_cache
    edited = _user_system(tmp_path, "4.0")  # four times as stiff: the period halves
    assert tree_cache.tree_key(edited, {"check_units": True}) != key
    stiff = edited.compile()
    assert not stiff.tree_from_cache
    # angular frequency sqrt(FACTOR·k/m): half a period of the first model is a full period of the second
    t_half = math.pi / math.sqrt(4e4 / 10.0)
    s1 = model.simulate(t_half, initial={"m.s": 0.01}, rtol=1e-10, atol=1e-12)["m.s"][-1]
    s4 = stiff.simulate(t_half, initial={"m.s": 0.01}, rtol=1e-10, atol=1e-12)["m.s"][-1]
    assert s1 == pytest.approx(-0.01, rel=1e-6)  # the far turning point
    assert s4 == pytest.approx(0.01, rel=1e-6)  # back at the start


def test_what_the_key_cannot_describe_is_compiled_the_ordinary_way(tmp_path, monkeypatch):
    monkeypatch.setenv("BONDSIM_CACHE", str(tmp_path / "cache"))
    s = _msd()
    s.children["m"].note = object()  # no attributes to key: the tree cannot be keyed
    assert tree_cache.tree_key(s, {"check_units": True}) is None
    model = s.compile()
    assert not model.tree_from_cache and not list((tmp_path / "cache").glob("*.compiled"))
    assert model.simulate(0.01, initial={"m.s": 0.01})["m.s"][0] == pytest.approx(0.01)


DIGEST = r"""
import bondsim as bs
from bondsim.components import Damper, Fixed, Mass, Spring

s = bs.System("msd")
f, k, m, d = s.add(Fixed("f")), s.add(Spring("k", k=4e4)), s.add(Mass("m", m=10.0)), s.add(Damper("d", d=200.0))
s.connect(f.flange, k.flange_a, d.flange_a)
s.connect(k.flange_b, d.flange_b, m.flange)
print(s.compile().code.digest)
"""


def test_the_generated_code_does_not_depend_on_the_hash_seed():
    """Two processes with different string hashing generate the same source (a set's
    order once decided how cse grouped the Jacobian's products: results differed at 1e-8)."""
    digests = set()
    for seed in ("1", "2"):  # (seeds whose set orders differ for this model)
        env = {**os.environ, "BONDSIM_CACHE": "off", "PYTHONHASHSEED": seed}
        done = subprocess.run([sys.executable, "-c", DIGEST], capture_output=True, text=True, env=env, timeout=300)
        assert done.returncode == 0, done.stderr[-3000:]
        digests.add(done.stdout.strip().splitlines()[-1])
    assert len(digests) == 1
