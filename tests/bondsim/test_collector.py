"""compile() and Python's cyclic garbage collector: paused during the compile, the model
put in its oldest generation afterwards, the collector's own state restored."""

from __future__ import annotations

import gc

from bondsim.components import Fixed, Mass, Spring

import bondsim as bs


def _oscillator(name: str) -> bs.System:
    s = bs.System(name)
    f, k, m = s.add(Fixed("f")), s.add(Spring("k", k=4e4)), s.add(Mass("m", m=10.0))
    s.connect(f.flange, k.flange_a)
    s.connect(k.flange_b, m.flange)
    return s


def test_compiled_model_joins_the_oldest_generation_of_the_collector():
    """compile() pauses the cyclic collector; what survives (the model) goes straight to its
    oldest generation (no young collection traverses it), nothing stays frozen, and a
    collector that was off stays off."""
    model = _oscillator("generations").compile()
    assert gc.isenabled() and gc.get_freeze_count() == 0
    assert not any(o is model.reduced for o in gc.get_objects(generation=0))
    assert any(o is model.reduced for o in gc.get_objects(generation=2))
    gc.disable()
    try:
        _oscillator("collector_off").compile()
        assert not gc.isenabled()
    finally:
        gc.enable()
