"""Deprecated: ``epply_pde.io`` is :mod:`epply_pde.atomic` since release 0.2;
this alias warns on import and goes in release 0.3."""

from .._moved import forward

__getattr__, __dir__ = forward("epply_pde.io", "epply_pde.atomic")
