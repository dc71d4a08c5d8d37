"""Deprecated: ``epply_pde.pde`` is :mod:`epply_pde.equation` since release 0.2;
this alias warns on import and goes in release 0.3."""

from .._moved import forward

__getattr__, __dir__ = forward("epply_pde.pde", "epply_pde.equation")
