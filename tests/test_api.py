"""The declared API: export maps, __all__, the curated top level, and its documentation.

Every library module declares ``__all__``; each package's lazy export map
(``pamident._lazy``) lists exactly the names of its modules' ``__all__`` (nothing stale,
nothing missing, no name shadowed by a submodule of the same name); the top level's
curated names resolve to what their modules define; and every name of the curated top
level — the user's entry points — has a docstring with an ``Examples`` section (they run
as doctests in the suite).
"""

import importlib
import inspect
import pkgutil

import pytest

import pamident

PACKAGES = sorted(info.name for info in pkgutil.walk_packages(pamident.__path__, "pamident.")
                  if info.ispkg and not info.name.startswith("pamident.cli"))
MODULES = sorted(info.name for info in pkgutil.walk_packages(pamident.__path__, "pamident.")
                 if not info.ispkg and not info.name.rsplit(".", 1)[1].startswith("_"))


@pytest.mark.parametrize("name", MODULES)
def test_every_module_declares_its_api(name):
    module = importlib.import_module(name)
    assert hasattr(module, "__all__"), f"{name} has no __all__"
    missing = [n for n in module.__all__ if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ names what it does not define: {missing}"


@pytest.mark.parametrize("name", PACKAGES)
def test_export_map_is_the_modules_all(name):
    package = importlib.import_module(name)
    exports = package._EXPORTS
    submodules = {info.name for info in pkgutil.iter_modules(package.__path__)}
    declared = {}
    for info in pkgutil.iter_modules(package.__path__):
        if info.ispkg or info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{name}.{info.name}")
        for n in module.__all__:
            if n not in submodules:   # reached as module.name: the submodule shadows it
                declared.setdefault(n, info.name)
    assert set(exports) == set(declared), (
        f"{name}: export map differs from its modules' __all__: "
        f"missing {sorted(set(declared) - set(exports))}, stale {sorted(set(exports) - set(declared))}")
    wrong = {n: (m, declared[n]) for n, m in exports.items() if declared[n] != m}
    assert not wrong, f"{name}: names mapped to the wrong module: {wrong}"
    assert not set(exports) & submodules, "an exported name would be shadowed by its submodule"
    for n, m in exports.items():
        assert getattr(package, n) is getattr(importlib.import_module(f"{name}.{m}"), n)


def test_top_level_names_resolve_to_their_definitions():
    for name, module in pamident._EXPORTS.items():
        obj = getattr(pamident, name)
        assert obj is getattr(importlib.import_module(f"pamident.{module}"), name)
    assert set(pamident.__all__) == set(pamident._EXPORTS)


ENTRY_POINTS = [n for n, m in pamident._EXPORTS.items() if m != "errors"]


@pytest.mark.parametrize("name", ENTRY_POINTS)
def test_entry_points_have_examples(name):
    obj = getattr(pamident, name)
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"pamident.{name} has no docstring"
    assert "Examples\n--------" in doc and ">>> " in doc, \
        f"pamident.{name}: a user entry point needs an Examples section with a doctest"
