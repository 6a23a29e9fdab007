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
        from .codegen import reduced_cache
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
        key = reduced_cache.flat_key(flat)  # a flat model seen before skips the structural passes
        cached = reduced_cache.load(key, flat)
        reduced, code_key = cached if cached is not None else (reduce(flat), None)
        t3 = time.perf_counter()
        model = CompiledModel(reduced, code_key=code_key)
        if cached is None:
            reduced_cache.store(key, reduced, model.code.key)
        t4 = time.perf_counter()
        self.timings = {"flatten": t1 - t0, "units": t2 - t1, "structure": t3 - t2, "codegen": t4 - t3}
        model.timings = dict(self.timings)
        model.structure_from_cache = cached is not None
        return model
