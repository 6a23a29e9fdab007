"""Numerical solution of a compiled model.

ODE (every algebraic block explicit) → SUNDIALS CVODE (BDF); semi-explicit
index-1 DAE (torn nonlinear blocks remain) → SUNDIALS IDA; every backend
(CVODE in C or through scikit-sundae, IDA, scipy's Radau/BDF/LSODA) solves
every model kind.  Events are located by the solvers' root finding; after each
event the affect is applied, the algebraic unknowns are made consistent again,
and the integrator restarts.  One module per concern: run (the simulation,
owner of parameters, modes and inputs), options, segment (the backend
interface), native_cvode, sundae, scipy, torn (a DAE for ODE backends), events,
initial, matching (initial equations), assemble (the Result), inputs, messages.
"""

from .events import EventContext
from .options import SOLVERS, SPARSE_STATES
from .run import Run, simulate

__all__ = ["SOLVERS", "SPARSE_STATES", "EventContext", "Run", "simulate"]
