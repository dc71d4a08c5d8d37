"""Shared fixtures: the paper's materials, and a non-interactive matplotlib."""

import sys
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
sys.path.insert(0, str(Path(__file__).parent))  # for reference.py

import epply_pde as ep


@pytest.fixture
def young_foam():
    """Fig. 1b,d and 3 of the paper: nu = 2, eps = 0.007, l0 = 0.8."""
    return ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)


@pytest.fixture
def carbopol():
    """Fig. 2: nu = 2, eps = 0, l0 = 0.65."""
    return ep.EPPLY.from_params("power_law", nu=2, eps=0.0, l0=0.65)
