"""Lazy re-exports for package ``__init__`` modules (PEP 562).

A package lists its public names and the module each comes from; a name's
module is imported the first time the name is used, so ``import spherical``
costs almost nothing and every command imports only what it needs.

Many modules are named for the one function they hold (``kernel.py`` gives
``kernel()``).  Importing such a submodule binds the *module* as an attribute
of its package, which would hide a function the package exports under the
same name.  The floors of ``spherical`` therefore do not export those
functions (``spherical.kernel`` is the function, ``spherical.maps.kernel`` the
module), while the flat packages ``cutting`` and ``remesh``, whose
``from cutting import latlong_atlas`` is the API, pass ``bind=True``: the
package then binds the function instead of the module, whatever was imported
before.  Their modules stay in ``sys.modules``: reach one with
``importlib.import_module("cutting.latlong_atlas")`` or ``from
cutting.latlong_atlas import ...`` (attribute access, ``import
cutting.latlong_atlas as m`` and ``mock.patch("cutting.latlong_atlas.x")``
give the function).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types

__all__ = ["exports"]


class _Package(types.ModuleType):
    """A package whose exported names stay bound to what it exports."""

    def __setattr__(self, name, value):
        table = self.__dict__.get("_EXPORTS", {})
        target = table.get(name)
        if (isinstance(value, types.ModuleType) and target is not None
                and importlib.util.resolve_name(target, self.__name__) == value.__name__
                and value.__name__.rsplit(".", 1)[-1] == name
                and hasattr(value, name)):
            value = getattr(value, name)
        super().__setattr__(name, value)


def exports(package, table, *, bind=False):
    """Module-level ``__getattr__`` and ``__dir__`` for ``package``.

    With ``bind``, also makes the package keep its exported names bound to
    the exported objects when a submodule of the same name is imported (see
    the module docstring); the package must then define ``_EXPORTS = table``
    at module level.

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
        setattr(sys.modules[package], name, value)  # later lookups skip this
        return value

    def __dir__():
        return sorted(set(sys.modules[package].__dict__) | set(table))

    module = sys.modules[package]
    if bind and not isinstance(module, _Package):
        module.__class__ = _Package
    return __getattr__, __dir__
