"""System: the top-level component, and compile() through the whole pipeline."""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Iterator

from .component import Component


@contextlib.contextmanager
def _without_cycle_collection() -> Iterator[None]:
    """Python's cyclic garbage collector paused (and restored as it was): a compile builds
    millions of short-lived expression objects, almost none in reference cycles, and the
    collector's full passes over them were a quarter of a large model's compile time
    (N = 1000 chain: 5.2 -> 4.1 s CPU, peak RSS 190 -> 220 MiB)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


class System(Component):
    """A model assembled from components: ``add`` them, ``connect`` their ports,
    then ``compile()``.  ``energy=True`` compiles it with the energy audit (bondsim.energy)
    unless ``compile(energy=...)`` says otherwise."""

    def __init__(self, name="system", energy: bool = False):
        super().__init__(name)
        self.timings: dict[str, float] = {}
        self.energy = bool(energy)

    def compile(self, check_units: bool = True, energy: bool | None = None):
        """Flatten → (energy audit) → check units → reduce → generate code; returns a CompiledModel.

        ``energy``: add the energy audit's quadrature states (``res.energy()``); None takes the
        System's own setting.

        A tree built the same way as one compiled before (in any process) is taken
        from the code cache before flattening (bondsim.codegen.tree_cache); a flat
        model seen before skips the structural passes (bondsim.codegen.reduced_cache).
        """
        from .codegen import cache, tree_cache

        energy = self.energy if energy is None else bool(energy)
        t0 = time.perf_counter()
        options = {"check_units": bool(check_units), "energy": energy}
        with _without_cycle_collection():
            # (the keys are for look-ups in the code cache: none are computed with the cache off)
            tree_key = tree_cache.tree_key(self, options) if cache.cache_dir() is not None else None
            hit = tree_cache.load(tree_key, self) if tree_key is not None else None
            lookup = time.perf_counter() - t0
            model = self._from_cache(*hit, energy) if hit is not None else self._compile(check_units, tree_key, energy)
        self.timings = {"tree cache": lookup, **self.timings}
        model.timings = dict(self.timings)
        return model

    def _from_cache(self, flat, reduced, code_key: str, energy: bool):
        from .compiled import CompiledModel

        t0 = time.perf_counter()
        audit = None
        if energy:  # the entry holds the audit's equations; its variables are declared on the live tree again
            from .energy import declare_energy_audit

            audit = declare_energy_audit(flat)
        model = CompiledModel(reduced, code_key=code_key, atoms=set())  # (a stored model has no implemented functions)
        self.timings = {"codegen": time.perf_counter() - t0}
        model.structure_from_cache = model.tree_from_cache = True
        model.energy_audit = audit
        return model

    def _compile(self, check_units: bool, tree_key: str | None, energy: bool):
        from .codegen import cache, reduced_cache, tree_cache
        from .compiled import CompiledModel
        from .flatten import check_units as _check_units
        from .flatten import flatten
        from .structure import reduce

        t0 = time.perf_counter()
        flat = flatten(self)
        audit = None
        if energy:  # (bondsim.energy imports the bond-graph package: only for a model that asks for the audit)
            from .energy import add_energy_audit

            audit = add_energy_audit(flat)
        t1 = time.perf_counter()
        if check_units:
            _check_units(flat)
        t2 = time.perf_counter()
        # a flat model seen before skips the structural passes
        key = reduced_cache.flat_key(flat) if cache.cache_dir() is not None else None
        cached = reduced_cache.load(key, flat) if key is not None else None
        reduced, code_key = cached if cached is not None else (reduce(flat), None)
        t3 = time.perf_counter()
        model = CompiledModel(reduced, code_key=code_key)
        if cached is None and key is not None:
            reduced_cache.store(key, reduced, model.code.key)
        if tree_key is not None:
            tree_cache.store(tree_key, flat, reduced, model.code.key, bool(model.code.functions))
        t4 = time.perf_counter()
        self.timings = {"flatten": t1 - t0, "units": t2 - t1, "structure": t3 - t2, "codegen": t4 - t3}
        model.energy_audit = audit
        model.structure_from_cache = cached is not None
        model.tree_from_cache = False
        return model
