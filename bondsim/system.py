"""System: the top-level component, and compile() through the whole pipeline."""

from __future__ import annotations

import time

from .component import Component


class System(Component):
    """A model assembled from components: ``add`` them, ``connect`` their ports,
    then ``compile()``."""

    def __init__(self, name="system"):
        super().__init__(name)
        self.timings = {}

    def compile(self, check_units=True):
        """Flatten → check units → reduce → generate code; returns a CompiledModel."""
        from .compiled import CompiledModel
        from .flatten import check_units as _check_units
        from .flatten import flatten
        from .structure import reduce

        t0 = time.perf_counter()
        flat = flatten(self)
        t1 = time.perf_counter()
        if check_units:
            _check_units(flat)
        t2 = time.perf_counter()
        reduced = reduce(flat)
        t3 = time.perf_counter()
        model = CompiledModel(reduced)
        t4 = time.perf_counter()
        self.timings = {"flatten": t1 - t0, "units": t2 - t1, "structure": t3 - t2, "codegen": t4 - t3}
        model.timings = dict(self.timings)
        return model
