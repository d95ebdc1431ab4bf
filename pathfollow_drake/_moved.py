"""Module paths of earlier releases, still importable: each old module name is an alias
of the module (or the modules) its contents live in now, with one
``DeprecationWarning`` naming the new path the first time it is imported."""

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

#: Old module (relative to the package) -> its new module(s), searched in order.
MOVED = {
    "catalog": ("cli.catalog",),
    "console": ("common.console",),
    "controller": ("systems.controller.system",),
    "drake_logging": ("common.drake_logging",),
    "errors": ("common.errors",),
    "figures": ("run.figures", "study.figures"),
    "gains": ("run.auto_gains",),
    "kernels": ("systems.planner.kernels", "systems.planner.orientation_kernels",
                "systems.controller.kernels", "robot.kernels", "paths.kernels",
                "common.numerics"),
    "laws": ("systems.controller.law", "systems.gains"),
    "limits": ("robot.limits", "systems.planner.system"),
    "monitor": ("run.monitor",),
    "multibody_plant": ("plants.contact.robot", "plants.contact.config",
                        "plants.contact.wheel_loop", "plants.contact.tipping",
                        "plants.contact.adapter", "plants.contact.geometry"),
    "orientation": ("systems.planner.orientation",),
    "output_folder": ("run.output_folder",),
    "parallel": ("study.cluster",),
    "path_following": ("systems.path_following", "systems.gains"),
    "path_source": ("systems.path_source",),
    "planner": ("systems.planner.system",),
    "plant": ("plants.reduced",),
    "reachability": ("run.reachability",),
    "results": ("run.results",),
    "scenarios": ("scenario",),
    "simulation": ("run.simulation", "study.cluster"),
    "tuning": ("visualization.tuning",),
    "yaml_files": ("common.yaml_files",),
}


def _alias(package: str, old: str, targets: tuple) -> types.ModuleType:
    """A module whose names are those of ``targets`` (the first that has a name wins)."""
    modules = [importlib.import_module(f"{package}.{t}") for t in targets]
    alias = types.ModuleType(f"{package}.{old}", f"Moved: see {package}.{targets[0]}.")

    def __getattr__(name):
        for module in modules:
            if hasattr(module, name):
                return getattr(module, name)
        raise AttributeError(f"module {package}.{old!r} has no attribute {name!r} (it moved "
                             f"to {', '.join(f'{package}.{t}' for t in targets)})")

    alias.__getattr__ = __getattr__
    alias.__dir__ = lambda: sorted({n for m in modules for n in dir(m)})
    alias.__all__ = sorted({n for m in modules for n in getattr(m, "__all__", ())})
    return alias


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def __init__(self, package: str):
        self.package = package

    def find_spec(self, fullname, path=None, target=None):
        head, _, old = fullname.rpartition(".")
        if head != self.package or old not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        old = spec.name.rpartition(".")[2]
        targets = MOVED[old]
        warnings.warn(f"{spec.name} moved to {self.package}.{targets[0]}"
                      + (f" (and {', '.join(targets[1:])})" if len(targets) > 1 else "")
                      + f"; import it from there or from {self.package}",
                      DeprecationWarning, stacklevel=4)
        return _alias(self.package, old, targets)

    def exec_module(self, module):
        pass


def install(package: str) -> None:
    """Make the old module paths of ``package`` importable (once per process)."""
    if not any(isinstance(f, _Finder) and f.package == package for f in sys.meta_path):
        sys.meta_path.append(_Finder(package))
