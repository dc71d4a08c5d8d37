"""Notations a person types, stated once for the messages and the help that show
them. Importing this module costs nothing (``epply --help`` reads it)."""

GRID_SYNTAX = (
    "name=start:stop:count (linear), name=start:stop:count:log (geometric) or "
    "name=v1,v2,..."
)
"""str: the parameter grid of a sweep (:func:`epply_pde.sweeps.parse_grid`)"""
