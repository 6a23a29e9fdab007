"""Code generation: ReducedModel → Python and C functions for the solvers.

``plan`` (the language-neutral evaluation plan, with cse), ``python`` and ``c``
(its printers), ``build`` (C compile and cffi load), ``cache`` (the on-disk code
cache) and ``generated`` (:func:`generate`, the entry point).
"""

from .generated import Backend, GeneratedCode, generate
from .plan import Layout, Plan

__all__ = ["Backend", "GeneratedCode", "Layout", "Plan", "generate"]
