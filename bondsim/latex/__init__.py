"""LaTeX export of a model: the flattened equations or the reduced system, fit for a report.

Modules, one concern each: ``names`` (escaping, units, numbers, readable symbol names),
``printer`` (sympy printer with bondsim names, numbers and mode logic), ``layout`` (width
estimate, line breaking, numbered equation blocks), ``sections`` and ``bodies`` (the parts of
a document), ``document`` (assembly, export, pdflatex).
"""

from .document import PdflatexError, compile_pdf, export_latex, latex_names, to_latex
from .names import LatexNamer, escape_text, unit_latex

__all__ = [
    "LatexNamer",
    "PdflatexError",
    "compile_pdf",
    "escape_text",
    "export_latex",
    "latex_names",
    "to_latex",
    "unit_latex",
]
