"""System: the top-level component, and compile() through the whole pipeline."""

from __future__ import annotations

import time

from .component import Component


class System(Component):
    """A model assembled from components: ``add`` them, ``connect`` their ports,
    then ``compile()``.  ``energy=True`` compiles it with the energy audit (bondsim.energy)
    unless ``compile(energy=...)`` says otherwise."""

    def __init__(self, name="system", energy: bool = False):
        super().__init__(name)
        self.timings: dict[str, float] = {}
        self.energy = bool(energy)

    def compile(self, check_units=True, energy: bool | None = None):
        """Flatten → (energy audit) → check units → reduce → generate code; returns a CompiledModel.

        ``energy``: add the energy audit's quadrature states (``res.energy()``); None takes the
        System's own setting."""
        from .codegen import reduced_cache
        from .compiled import CompiledModel
        from .energy import add_energy_audit
        from .flatten import check_units as _check_units
        from .flatten import flatten
        from .structure import reduce

        t0 = time.perf_counter()
        flat = flatten(self)
        audit = add_energy_audit(flat) if (self.energy if energy is None else energy) else None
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
        model.energy_audit = audit
        model.structure_from_cache = cached is not None
        return model
