"""Lazy attribute loading for the package and its subpackages.

``import pamident`` must stay cheap (the command line starts in a few tens of
milliseconds; numpy, scipy, pandas and matplotlib load only when a command needs them), so
packages name their public attributes here and import the defining module on first access
— the pattern of SciPy's ``lazy_loader``. ``tests/test_api.py`` checks every map against
the modules' ``__all__``, so a map cannot go stale.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Mapping


def attach(package: str, path, exports: Mapping[str, str] | None = None
           ) -> tuple[Callable, Callable, list[str]]:
    """``(__getattr__, __dir__, __all__)`` for a package with lazily imported contents.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    path : list of str
        The package's ``__path__`` (its submodules are found there, not listed by hand).
    exports : mapping of str to str, optional
        Public name → submodule (relative to ``package``) that defines it.

    Returns
    -------
    tuple
        The module-level ``__getattr__`` and ``__dir__`` functions and ``__all__``.
    """
    exports = dict(exports or {})
    submodules = {m.name for m in pkgutil.iter_modules(path) if not m.name.startswith("_")}

    def __getattr__(name: str):
        if name in exports:
            module = importlib.import_module(f"{package}.{exports[name]}")
            return getattr(module, name)
        if name in submodules:
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(exports) | submodules)

    return __getattr__, __dir__, sorted(exports)
