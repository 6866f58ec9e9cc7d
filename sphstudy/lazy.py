"""Package attributes imported on first use (PEP 562), so that importing a package loads
only the modules its caller touches: ``sphstudy --help``, ``validate`` and ``run`` then
load neither dask nor matplotlib (nor scipy's optimisers nor pint)."""

import importlib
import sys


def exports(package, names):
    """``__getattr__`` and ``__dir__`` for ``package``, whose attribute ``name`` is the
    attribute of that name of the module ``names[name]`` (relative to ``package``)."""

    def __getattr__(name):
        if name not in names:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(names[name], package), name)

    def __dir__():
        return sorted({*names, *vars(sys.modules[package])})

    return __getattr__, __dir__
