"""Deprecated: ``epply_pde.gap.pde`` is :mod:`epply_pde.gap.equation` since release 0.2;
this alias warns on import and goes in release 0.3."""

from ..._moved import forward

__getattr__, __dir__ = forward("epply_pde.gap.pde", "epply_pde.gap.equation")
