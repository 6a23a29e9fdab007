"""Shared fixtures and small model builders for the bondsim tests."""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pytest
from bondsim.components.mechanical import Damper, Fixed, Mass, Spring

import bondsim as bs

# the code cache of the test session lives in a private folder, not in ~/.cache
os.environ.setdefault("BONDSIM_CACHE", tempfile.mkdtemp(prefix="bondsim-cache-"))


def _build_msd(k=4e4, d=200.0, m=10.0, g=0.0, s0=0.0, s_rel0=0.0, name="msd"):
    """Fixed — (Spring ∥ Damper) — Mass; returns (system, components dict)."""
    sys = bs.System(name)
    ground = sys.add(Fixed("ground", s0=s0))
    spring = sys.add(Spring("spring", k=k, s_rel0=s_rel0))
    damper = sys.add(Damper("damper", d=d))
    body = sys.add(Mass("body", m=m, g=g))
    sys.connect(ground.flange, spring.flange_a, damper.flange_a)
    sys.connect(spring.flange_b, damper.flange_b, body.flange)
    return sys, dict(ground=ground, spring=spring, damper=damper, body=body)


def _msd_closed_form(t, x0, k, d, m):
    """Free response of an underdamped oscillator released at rest from x0."""
    wn = np.sqrt(k / m)
    zeta = d / (2.0 * np.sqrt(k * m))
    wd = wn * np.sqrt(1.0 - zeta**2)
    return x0 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))


@pytest.fixture
def build_msd():
    """Builder ``build_msd(k=, d=, m=, g=, s0=, s_rel0=) -> (System, components)``."""
    return _build_msd


@pytest.fixture
def msd_closed_form():
    """``msd_closed_form(t, x0, k, d, m)``: underdamped free response released at rest."""
    return _msd_closed_form


@pytest.fixture
def msd():
    """A compiled mass–spring–damper (k=4e4 N/m, d=200 N·s/m, m=10 kg) and its parameters."""
    sys, _ = _build_msd()
    return sys.compile(), dict(k=4e4, d=200.0, m=10.0)
