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

    def compile(self, check_units: bool = True):
        """Flatten → check units → reduce → generate code; returns a CompiledModel.

        A tree built the same way as one compiled before (in any process) is taken
        from the code cache before flattening (bondsim.codegen.tree_cache); a flat
        model seen before skips the structural passes (bondsim.codegen.reduced_cache).
        """
        from .codegen import tree_cache

        t0 = time.perf_counter()
        tree_key = tree_cache.tree_key(self, {"check_units": bool(check_units)})
        hit = tree_cache.load(tree_key, self) if tree_key is not None else None
        lookup = time.perf_counter() - t0
        model = self._from_cache(*hit) if hit is not None else self._compile(check_units, tree_key)
        self.timings = {"tree cache": lookup, **self.timings}
        model.timings = dict(self.timings)
        return model

    def _from_cache(self, flat, reduced, code_key: str):
        from .compiled import CompiledModel

        t0 = time.perf_counter()
        model = CompiledModel(reduced, code_key=code_key, atoms=set())  # (a stored model has no implemented functions)
        self.timings = {"codegen": time.perf_counter() - t0}
        model.structure_from_cache = model.tree_from_cache = True
        return model

    def _compile(self, check_units: bool, tree_key: str | None):
        from .codegen import reduced_cache, tree_cache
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
        if tree_key is not None:
            tree_cache.store(tree_key, flat, reduced, model.code.key, bool(model.code.functions))
        t4 = time.perf_counter()
        self.timings = {"flatten": t1 - t0, "units": t2 - t1, "structure": t3 - t2, "codegen": t4 - t3}
        model.structure_from_cache = cached is not None
        model.tree_from_cache = False
        return model
