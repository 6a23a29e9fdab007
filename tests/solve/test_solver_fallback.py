"""solver="auto" on a torn DAE: C CVODE first, IDA where CVODE's state-space form fails.

Stiff oil with free air (oil.bulk_modulus 1e12 Pa, 0.1 % air) makes each oil chamber's pressure a
torn unknown whose inner Newton fails at the drop's first step, so CVODE's corrector fails there
(flag -4) although the DAE is well posed.  The run must go on with IDA from the failed segment's
start, say so in res.info, and give what an IDA run from the beginning gives."""

from __future__ import annotations

import numpy as np
import pytest
from bondsim.models import drop_test, load_strut

from bondsim.compiled import CompiledModel

STIFF_WITH_AIR = {"oil.bulk_modulus": 1e12, "oil.expansion": 1e-9, "oil.air_fraction": 1e-3}
DURATION = 0.05  # s: through touchdown, the floating stages and the peak of the orifice flow


def _drop(solver: str | None, monkeypatch: pytest.MonkeyPatch):
    if solver is not None:
        simulate = CompiledModel.simulate
        monkeypatch.setattr(CompiledModel, "simulate", lambda self, *a, **k: simulate(self, *a, **k, solver=solver))
    return drop_test(load_strut("seed_two_stage", eos="pr", overrides=STIFF_WITH_AIR), duration=DURATION)


def test_cvode_alone_fails_on_stiff_oil_with_air(monkeypatch):
    """The case the fallback exists for (if CVODE learns to run it, this test says the fallback is moot)."""
    from bondsim import SimulationError

    with pytest.raises(SimulationError, match="CVODE failed"):
        _drop("cvode", monkeypatch)


def test_auto_goes_on_with_ida_and_gives_ida_result(monkeypatch):
    auto = _drop(None, monkeypatch)
    assert auto.info["solver"] == "ida"
    assert auto.info["stats"]["fallback_segments"] >= 1
    assert auto.info["energy_balance_error"] < 1e-4  # the port powers' budget closes
    with monkeypatch.context() as patch:
        ida = _drop("ida", patch)
    for name in ("force", "stroke", "strut.lower.p", "strut.primary.p"):
        np.testing.assert_allclose(auto[name], ida[name], rtol=1e-9, atol=1e-9 * np.abs(ida[name]).max(), err_msg=name)


def test_a_torn_dae_that_cvode_runs_keeps_cvode(monkeypatch):
    """Pure stiff oil: the strut is torn (the gas chamber's oil fill) and C CVODE runs it: no fallback."""
    res = drop_test(
        load_strut("seed_two_stage", eos="pr", overrides={"oil.bulk_modulus": 1e12, "oil.expansion": 1e-9}),
        duration=DURATION,
    )
    assert res.model.layout.tears
    assert res.info["solver"] == "cvode"
    assert "fallback_segments" not in res.info["stats"]
