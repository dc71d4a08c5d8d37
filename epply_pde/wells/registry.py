"""The registry of wells: a module dict, a small decorator and lazy entry points.

Third-party packages add wells through the entry-point group ``epply_pde.wells``;
each entry point names a :class:`~epply_pde.wells.base.Well` subclass, registered
under the entry point's name the first time a well is looked up.
"""

from __future__ import annotations

import dataclasses
from importlib import metadata

from .base import Well

ENTRY_POINT_GROUP = "epply_pde.wells"

_REGISTRY: dict[str, type[Well]] = {}
_entry_points_loaded = False


def register_well(name: str):
    """Class decorator that registers a :class:`Well` subclass under `name`.

    Raises:
        ValueError: if `name` is taken, or is not a valid identifier
        TypeError: if the decorated class is not a Well subclass
    """
    if not isinstance(name, str) or not name.isidentifier():
        msg = f"well name {name!r} must be a Python identifier, e.g. 'my_well'"
        raise ValueError(msg)

    def decorator(cls):
        """Register `cls` under `name` (refusing a name taken) and return it
        unchanged."""
        if not (isinstance(cls, type) and issubclass(cls, Well)):
            msg = f"{cls!r} must subclass epply_pde.wells.Well to be registered"
            raise TypeError(msg)
        if name in _REGISTRY:
            other = _REGISTRY[name]
            msg = (
                f"a well named {name!r} is already registered "
                f"({other.__module__}.{other.__qualname__}); choose another name"
            )
            raise ValueError(msg)
        cls.name = name
        _REGISTRY[name] = cls
        return cls

    return decorator


def _load_entry_points() -> None:
    """Register the wells that installed packages advertise (once per process)."""
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in _REGISTRY:
            continue  # the package registered it on import already
        cls = ep.load()
        register_well(ep.name)(cls)


def available_wells() -> list[str]:
    """Return the sorted names of all known wells, plugins included."""
    _load_entry_points()
    return sorted(_REGISTRY)


def get_well(spec: str | Well, **params) -> Well:
    """Return a well from its name and parameters, or the well object itself.

    Args:
        spec: a registered name such as ``"power_law"``, or a :class:`Well`
        **params: the well's shape parameters (e.g. ``nu=2, eps=1e-3``); only with a
            name

    Raises:
        ValueError: for an unknown name (the message lists the known ones), for
            parameters the well does not take, and for out-of-range values
    """
    if isinstance(spec, Well):
        if params:
            msg = (
                f"parameters {sorted(params)} were given with a well object "
                f"{spec.describe()}; use well.replace(...) to change them"
            )
            raise ValueError(msg)
        return spec
    if not isinstance(spec, str):
        msg = f"well must be a name or a Well object, not {type(spec).__name__}"
        raise TypeError(msg)
    if spec not in _REGISTRY:
        _load_entry_points()
    try:
        cls = _REGISTRY[spec]
    except KeyError:
        known = ", ".join(available_wells())
        msg = f"unknown well {spec!r}; known wells are: {known}"
        raise ValueError(msg) from None
    accepted = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        msg = (
            f"well {spec!r} does not take {', '.join(unknown)}; "
            f"its parameters are: {', '.join(accepted) or 'none'}"
        )
        raise ValueError(msg)
    return cls(**params)


def well_parameters(name: str) -> list[str]:
    """Return the parameter names that the well `name` accepts."""
    cls = get_well(name).__class__
    return [f.name for f in dataclasses.fields(cls)]
