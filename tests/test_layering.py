"""The package's layers (``docs/architecture.md``): data flows one way, and the imports say so.

Every module of ``hexapod_pin`` is placed in one layer below; a folder is one layer (``kinematics.*``). A module may
import modules of its own layer and of lower layers only, and the import graph has no cycles. Every import counts,
those inside functions included (an import moved into a function hides a cycle from Python, not from this test); the
one exception is the body of ``if __name__ == "__main__":``, which makes a module runnable as a command and is not a
dependency of anything; an import under ``if TYPE_CHECKING:`` (annotations only) counts for the layers but not for
cycles.
A new module fails the test until it is given a layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hexapod_pin"

#: The layers, lowest first, with the modules of each (dotted names below ``hexapod_pin``; a name ending in ``.*``
#: stands for that subpackage and every module in it).
LAYERS: dict[str, tuple[str, ...]] = {
    # numbers, errors, files, the former module paths, the compiled kernels: no physics above them
    "foundation": (
        "errors",
        "_numbers",
        "_row_results",
        "_version",
        "_entry",
        "_moved",
        "constants",
        "atomic_io",
        "output_folder",
        "_kernels.*",
    ),
    # a hexapod's data: bodies, the dataclass, the reference design, files; rotations and input checks on designs
    "design": ("design.*", "_checks", "rotations", "states"),
    # the generated URDF (the open tree and its collision geometry)
    "description": ("description.*",),
    # geometry from the design alone: IK, J_p, FK, all assembly modes, workspace, singularity, leg interference
    "kinematics": ("kinematics.*",),
    # the Pinocchio model with its loop closures (and its MuJoCo counterpart, and coal's cross-check)
    "model": ("model.*",),
    # M, G, g, the eq. (2) feedforward, the Newton-Euler oracle, the 1-DOF example
    "dynamics": ("dynamics.*",),
    # the control laws, the sensors and the state estimator
    "control": (
        "control.*",
        "estimation",
        "estimation.filter",
        "estimation.model",
        "estimation.rig",
        "estimation.sensors",
    ),
    # motions, the constrained forward-dynamics plant, the closed loop and its results
    "simulation": ("simulation.*",),
    # the paper's studies and everything built from many runs
    "studies": ("studies.*", "estimation.__main__", "identification.*", "sweeps.*"),
    # what a user touches: the viewer, the command line, the package's front door
    "interface": ("viewer", "cli", "__main__", ""),
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_main_guard(node: ast.AST) -> bool:
    if not isinstance(node, ast.If) or not isinstance(node.test, ast.Compare):
        return False
    t = node.test
    return (
        isinstance(t.left, ast.Name)
        and t.left.id == "__name__"
        and len(t.comparators) == 1
        and isinstance(t.comparators[0], ast.Constant)
        and t.comparators[0].value == "__main__"
    )


def _is_type_checking(node: ast.AST) -> bool:
    """``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``): imports for annotations only, never run."""
    if not isinstance(node, ast.If):
        return False
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _nodes(tree: ast.AST, runtime_only: bool = False):
    """Every node of ``tree`` but those under ``if __name__ == "__main__":``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(
            c
            for c in ast.iter_child_nodes(node)
            if not _is_main_guard(c) and not (runtime_only and _is_type_checking(c))
        )


def _imports(path: Path, modules: set[str], runtime_only: bool = False) -> set[str]:
    """The package modules ``path`` imports (``from X import Y`` counts ``X.Y`` when that is a module)."""
    name = _module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    package = [p for p in package if p]
    found = set()
    for node in _nodes(ast.parse(path.read_text(encoding="utf-8")), runtime_only):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and (node.module == "hexapod_pin" or node.module.startswith("hexapod_pin.")):
                target = node.module[len("hexapod_pin.") :] if node.module != "hexapod_pin" else ""
            else:
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}" if target else alias.name
                found.add(sub if sub in modules else target)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "hexapod_pin" or alias.name.startswith("hexapod_pin."):
                    found.add(alias.name[len("hexapod_pin.") :] if alias.name != "hexapod_pin" else "")
    return found - {name}


def _graph(runtime_only: bool = False) -> dict[str, set[str]]:
    """Each module's package imports; ``runtime_only`` leaves out those under ``if TYPE_CHECKING:``."""
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {m: _imports(p, set(paths), runtime_only) for m, p in paths.items()}


def _layer_of() -> dict[str, int]:
    modules = set(_graph())
    out: dict[str, int] = {}
    for rank, names in enumerate(LAYERS.values()):
        for n in names:
            hits = [m for m in modules if m == n[:-2] or m.startswith(n[:-1])] if n.endswith(".*") else [n]
            for m in hits:
                out.setdefault(m, rank)
    return out


def test_every_module_has_a_layer():
    layer = _layer_of()
    missing = sorted(m or "hexapod_pin" for m in _graph() if m not in layer)
    assert not missing, f"give these modules a layer in tests/test_layering.py (and docs/architecture.md): {missing}"
    stale = sorted(n for names in LAYERS.values() for n in names if not n.endswith(".*") and n not in _graph())
    assert not stale, f"these modules no longer exist: {stale}"


def test_no_module_imports_a_higher_layer():
    layer, names = _layer_of(), list(LAYERS)
    bad = [
        f"{m or 'hexapod_pin'} ({names[layer[m]]}) imports {t or 'hexapod_pin'} ({names[layer[t]]})"
        for m, targets in sorted(_graph().items())
        for t in sorted(targets)
        if m in layer and t in layer and layer[t] > layer[m]
    ]
    assert not bad, "\n".join(bad)


def test_the_import_graph_has_no_cycles():
    graph = _graph(runtime_only=True)  # an annotation may name a module that imports this one; upward, never
    state: dict[str, int] = {}  # 1: on the path, 2: done
    cycles: list[list[str]] = []

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                cycles.append(path[path.index(t) :] + [t])
            elif t not in state:
                visit(t, [*path, t])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "\n".join(" -> ".join(x or "hexapod_pin" for x in c) for c in cycles)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("from .design import HexapodDesign\n", {"design"}),
        ("def f():\n    from .studies import run_study\n", {"studies"}),  # inside a function: still counted
        ('if __name__ == "__main__":\n    from .cli import main\n', set()),  # a command's entry: not counted
        ("from . import design, urdf\n", {"design", "urdf"}),
        ("import hexapod_pin.model\n", {"model"}),
        ("if TYPE_CHECKING:\n    from .model import M\n", {"model"}),  # an annotation's import: a layer dependency
    ],
)
def test_the_import_reader(tmp_path, source, expected, monkeypatch):
    """The checker itself reads function-level imports, ``from . import`` of modules and absolute imports."""
    fake = tmp_path / "hexapod_pin"
    fake.mkdir()
    for m in ("design", "studies", "cli", "urdf", "model", "probe"):
        (fake / f"{m}.py").write_text("")
    (fake / "probe.py").write_text(source)
    monkeypatch.setattr(__import__(__name__), "PACKAGE", fake)
    assert _imports(fake / "probe.py", {"design", "studies", "cli", "urdf", "model", "probe", ""}) == expected


def test_the_flat_layouts_module_paths_still_import(recwarn):
    """Every former module path (before the folders) imports the module that holds it now, with a DeprecationWarning."""
    import importlib
    import sys

    from hexapod_pin._moved import MOVED

    for old, new in MOVED.items():
        sys.modules.pop(old, None)
        with pytest.warns(DeprecationWarning, match=new.replace(".", r"\.")):
            module = importlib.import_module(old)
        assert module is importlib.import_module(new)
        sys.modules.pop(old, None)
    assert set(MOVED.values()) <= set(f"hexapod_pin.{m}" for m in _graph())
    import hexapod_pin

    # the package's functions named like a former module are still the functions
    assert callable(hexapod_pin.forward_kinematics) and callable(hexapod_pin.assembly_modes)


def test_the_former_modules_that_became_folders_keep_their_names():
    """``from hexapod_pin.kinematics import inverse_kinematics`` (and the other six) work as before the folders."""
    import hexapod_pin.control
    import hexapod_pin.design
    import hexapod_pin.dynamics
    import hexapod_pin.kinematics
    import hexapod_pin.model
    import hexapod_pin.simulation
    import hexapod_pin.studies

    assert hexapod_pin.kinematics.inverse_kinematics is hexapod_pin.inverse_kinematics
    assert hexapod_pin.design.HexapodDesign is hexapod_pin.HexapodDesign
    assert hexapod_pin.model.HexapodModel is hexapod_pin.HexapodModel
    assert hexapod_pin.dynamics.inverse_dynamics is hexapod_pin.inverse_dynamics
    assert hexapod_pin.control.ComputedTorque is hexapod_pin.ComputedTorque
    assert hexapod_pin.simulation.simulate is hexapod_pin.simulate
    assert callable(hexapod_pin.studies.run_study)


def _private_uses(path: Path) -> list[str]:
    """``x._name`` on anything but ``self``/``cls`` (or a standard-library module), and ``from M import _name``
    where ``M`` is a public module of another folder."""
    name = _module_name(path)
    folder = name.rsplit(".", 1)[0] if "." in name else ""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            base = node.value
            if not (isinstance(base, ast.Name) and base.id in ("self", "cls", "os", "sys")):
                out.append(f"{ast.unparse(node)} (line {node.lineno})")
        elif isinstance(node, ast.ImportFrom) and node.level:
            base = package[: len(package) - node.level + 1]
            source = ".".join(base + ([node.module] if node.module else []))
            source_folder = source.rsplit(".", 1)[0] if "." in source else ""
            private_module = any(part.startswith("_") for part in source.split("."))
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    if source_folder != folder and not private_module:
                        out.append(f"from {source} import {alias.name} (line {node.lineno})")
    return out


def test_no_module_touches_another_modules_private_names():
    """Issue 12: a module reads other modules' public names only (a private helper module, ``_numbers`` or
    ``_kernels/*``, may share its underscored helpers; a folder may share them among its modules)."""
    bad = {str(p.relative_to(PACKAGE)): u for p in sorted(PACKAGE.rglob("*.py")) if (u := _private_uses(p))}
    assert not bad, "\n".join(f"{f}: {', '.join(u)}" for f, u in bad.items())


#: The packed buffers of the compiled kernels (``hexapod_pin._kernels.layout``; ``dc``: the kinematics' design
#: constants, ``hexapod_pin.kinematics.inverse.design_constants``).
_BUFFERS = {"cf", "ci", "ws", "rk", "dc", "sd"}


def test_no_index_arithmetic_on_the_kernels_buffers_outside_the_kernels():
    """Issue 12: outside ``_kernels/`` no module indexes a packed buffer by a number: the offsets have names
    (``_kernels/layout.py``; the design constants' ``DC_*``), and only a component within a block (``dc[j + 2]``)
    is a literal."""
    bad = []
    for p in sorted(PACKAGE.rglob("*.py")):
        if "_kernels" in p.parts:
            continue
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Subscript):
                target = node.value.attr if isinstance(node.value, ast.Attribute) else getattr(node.value, "id", "")
                numbers = [
                    n.value for n in ast.walk(node.slice) if isinstance(n, ast.Constant) and type(n.value) is int
                ]
                names = [n for n in ast.walk(node.slice) if isinstance(n, ast.Name)]
                # an offset is a name; a small literal is a component within a block (``dc[j + 2]``, the z of a leg)
                if target in _BUFFERS and numbers and (not names or max(numbers) > 8):
                    bad.append(f"{p.relative_to(PACKAGE)}:{node.lineno}: {ast.unparse(node)}")
    assert not bad, "\n".join(bad)
