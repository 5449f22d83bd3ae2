"""Every public function and class constructor documents every argument (numpydoc).

Modelled on python-control's docstring test: the signature is the truth, and the docstring
must name each argument in a numpydoc entry ``name : type`` (``*args``/``**kwargs`` excepted).
Scope, as in python-control: module-level functions and class constructors (dataclass
fields are documented in the class docstring). Methods are left to review.
"""

import importlib
import inspect
import pkgutil
import re

import pytest

import pamident

_SKIP_MODULES = {"pamident.cli"}  # argparse glue: documented by --help instead


def _modules():
    for info in pkgutil.walk_packages(pamident.__path__, "pamident."):
        if any(info.name == s or info.name.startswith(s + ".") for s in _SKIP_MODULES):
            continue
        yield info.name


def _documented_names(doc: str) -> set[str]:
    """Names of numpydoc entries: unindented lines ``name : type`` or ``a, b : type``."""
    names: set[str] = set()
    for line in doc.splitlines():
        m = re.match(r"^([*\w][\w, *]*?)\s+:(\s|$)", line)
        if m:
            names.update(n.strip().lstrip("*") for n in m.group(1).split(","))
    return names


def _params(obj):
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values()
            if p.name not in ("self", "cls") and p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]


def _public_objects():
    for modname in _modules():
        mod = importlib.import_module(modname)
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != modname:
                continue
            if inspect.isfunction(obj):
                yield f"{modname}.{name}", obj, obj
            elif inspect.isclass(obj):
                # the class docstring documents the constructor (dataclass fields)
                init = obj.__init__ if "__init__" in vars(obj) or hasattr(obj, "__dataclass_fields__") else None
                if init is not None and not issubclass(obj, BaseException):
                    yield f"{modname}.{name}", init, obj


_CASES = list(_public_objects())


@pytest.mark.parametrize("qualname, func, holder", _CASES, ids=[c[0] for c in _CASES])
def test_every_argument_is_documented(qualname, func, holder):
    params = _params(func)
    if not params:
        return
    doc = inspect.getdoc(holder) or ""
    missing = [p for p in params if p not in _documented_names(doc)]
    assert not missing, f"{qualname}: undocumented argument(s) {missing}"
