"""The module paths of the flat layout (before issue 12's folders) keep importing, with a DeprecationWarning.

``import hexapod_pin.forward_kinematics`` gives the module ``hexapod_pin.kinematics.forward`` itself (one module
object under two names, so ``monkeypatch`` on either name patches the same thing). The former modules that became
folders (``hexapod_pin.kinematics``, ``.design``, ``.model``, ``.dynamics``, ``.control``, ``.simulation``,
``.studies``) re-export their names from the folder's ``__init__`` instead.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

#: former module -> its module now.
MOVED: dict[str, str] = {
    "hexapod_pin._design_values": "hexapod_pin.design._values",
    "hexapod_pin.assembly_modes": "hexapod_pin.kinematics.assembly_modes",
    "hexapod_pin.batch_kernel": "hexapod_pin._kernels.batch",
    "hexapod_pin.batch_simulation": "hexapod_pin.simulation.batch",
    "hexapod_pin.batch_studies": "hexapod_pin.studies.batch",
    "hexapod_pin.bodies": "hexapod_pin.design.bodies",
    "hexapod_pin.collision": "hexapod_pin.model.collision",
    "hexapod_pin.design_io": "hexapod_pin.design.files",
    "hexapod_pin.envelope": "hexapod_pin.studies.envelope",
    "hexapod_pin.forward_kinematics": "hexapod_pin.kinematics.forward",
    "hexapod_pin.frequency_response": "hexapod_pin.studies.frequency_response",
    "hexapod_pin.homotopy_kernel": "hexapod_pin._kernels.homotopy",
    "hexapod_pin.homotopy_rk4": "hexapod_pin._kernels.homotopy_rk4",
    "hexapod_pin.interference": "hexapod_pin.kinematics.interference",
    "hexapod_pin.interference_kernel": "hexapod_pin._kernels.interference",
    "hexapod_pin.isolation_1dof": "hexapod_pin.dynamics.isolation_1dof",
    "hexapod_pin.ladder": "hexapod_pin.studies.ladder",
    "hexapod_pin.mjcf": "hexapod_pin.model.mjcf",
    "hexapod_pin.newton_euler": "hexapod_pin.dynamics.newton_euler",
    "hexapod_pin.payload": "hexapod_pin.design.payload",
    "hexapod_pin.reference_design": "hexapod_pin.design.reference",
    "hexapod_pin.result_io": "hexapod_pin.simulation.result_io",
    "hexapod_pin.sensors": "hexapod_pin.control.sensors",
    "hexapod_pin.singularity": "hexapod_pin.kinematics.singularity",
    "hexapod_pin.study_command": "hexapod_pin.studies.command",
    "hexapod_pin.study_solver": "hexapod_pin.kinematics.study_solver",
    "hexapod_pin.trajectories": "hexapod_pin.simulation.trajectories",
    "hexapod_pin.tree_kernel": "hexapod_pin._kernels.tree",
    "hexapod_pin.urdf": "hexapod_pin.description.urdf",
    "hexapod_pin.workspace": "hexapod_pin.kinematics.workspace",
}


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds a former module path and loads it as the module that now holds it."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        warnings.warn(
            f"{spec.name} moved to {MOVED[spec.name]}; import it from there", DeprecationWarning, stacklevel=2
        )
        return importlib.import_module(MOVED[spec.name])

    def exec_module(self, module) -> None:
        """The module is already executed under its new name."""


class _Package(types.ModuleType):
    """The package's module type: importing a former module path does not replace the package's function of the
    same name (``hexapod_pin.forward_kinematics`` and ``hexapod_pin.assembly_modes`` stay the functions; Python sets
    a submodule as an attribute of its package once it is loaded)."""

    def __setattr__(self, name: str, value: object) -> None:
        current = self.__dict__.get(name)
        moved = f"{self.__name__}.{name}" in MOVED
        if (
            moved
            and isinstance(value, types.ModuleType)
            and current is not None
            and not isinstance(current, types.ModuleType)
        ):
            return
        super().__setattr__(name, value)


def install(package: str = "hexapod_pin") -> None:
    """Put the finder on ``sys.meta_path`` once, and give ``package`` the module type above."""
    if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedModuleFinder())
    sys.modules[package].__class__ = _Package
