"""Lazy re-exports for package ``__init__`` modules (PEP 562).

A package lists its public names and the module each comes from; a name's
module is imported the first time the name is used, so ``import spherical``
costs almost nothing and every command imports only what it needs.
"""

from __future__ import annotations

import importlib

__all__ = ["exports"]


def exports(package, table):
    """Module-level ``__getattr__`` and ``__dir__`` for ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : dict of str -> str
        Public name -> module that defines it, absolute (``"spherical.mesh.io"``)
        or relative to ``package`` (``".io"``).  A module itself is exported by
        mapping its name to its own path.

    Returns
    -------
    getattr, dir : callables
        To assign to the package's ``__getattr__`` and ``__dir__``.
    """

    def __getattr__(name):
        try:
            target = table[name]
        except KeyError:
            raise AttributeError(
                f"module {package!r} has no attribute {name!r}") from None
        module = importlib.import_module(target, package)
        # a name that is the module itself (e.g. ``errors``)
        value = module if module.__name__.rsplit(".", 1)[-1] == name and not hasattr(
            module, name) else getattr(module, name)
        globals_ = importlib.import_module(package).__dict__
        globals_[name] = value  # later lookups skip __getattr__
        return value

    def __dir__():
        pkg = importlib.import_module(package)
        return sorted(set(pkg.__dict__) | set(table))

    return __getattr__, __dir__
