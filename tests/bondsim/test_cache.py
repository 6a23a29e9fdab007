"""The code cache: a second compile() of the same model in a new process reuses
the generated code and gives identical results."""

import json
import os
import subprocess
import sys

SCRIPT = r"""
import json, time
import bondsim as bs
from bondsim.components import Damper, Fixed, Mass, Spring
sys_ = bs.System("msd")
g, k, d, m = (sys_.add(Fixed("g")), sys_.add(Spring("k", k=4e4)), sys_.add(Damper("d", d=200.0)),
              sys_.add(Mass("m", m=10.0)))
sys_.connect(g.flange, k.flange_a, d.flange_a)
sys_.connect(k.flange_b, d.flange_b, m.flange)
model = sys_.compile()
res = model.simulate(0.2, initial={"m.s": 0.01}, rtol=1e-10, atol=1e-12)
print(json.dumps({"cached": model.code.from_cache, "s": list(res["m.s"][-3:]), "source": model.code.source}))
"""


def _run(env):
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_second_compile_in_a_new_process_uses_the_cache(tmp_path):
    env = {**os.environ, "BONDSIM_CACHE": str(tmp_path / "cache"), "PYTHONHASHSEED": "random"}
    first, second = _run(env), _run(env)
    assert first["cached"] is False and second["cached"] is True
    assert second["source"] == first["source"]
    assert second["s"] == first["s"]  # bit-identical numbers
    assert len(list((tmp_path / "cache").glob("*.json"))) == 1


def test_cache_can_be_switched_off(tmp_path):
    env = {**os.environ, "BONDSIM_CACHE": "off"}
    assert _run(env)["cached"] is False
    assert _run(env)["cached"] is False
