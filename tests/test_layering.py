"""The package's layers (``docs/architecture.md``): data flows one way, and the imports say so.

Every module of ``hexapod_pin`` is placed in one layer below. A module may import modules of its own layer and of
lower layers only, and the import graph has no cycles. Every import counts, those inside functions included (an
import moved into a function hides a cycle from Python, not from this test); the one exception is the body of
``if __name__ == "__main__":``, which makes a module runnable as a command and is not a dependency of anything.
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
    # numbers, errors, files, the compiled kernels: no physics above them
    "foundation": (
        "errors",
        "_numbers",
        "_version",
        "_entry",
        "constants",
        "atomic_io",
        "tree_kernel",
        "loop_kernel",
        "homotopy_kernel",
        "homotopy_rk4",
        "interference_kernel",
        "batch_kernel",
    ),
    # a hexapod's data: bodies, the dataclass, the reference design, files, rotations and input checks on designs
    "design": (
        "_design_values",
        "bodies",
        "reference_design",
        "design",
        "design_io",
        "payload",
        "_checks",
        "rotations",
    ),
    # the generated URDF (the open tree and its collision geometry)
    "description": ("urdf",),
    # geometry from the design alone: IK, J_p, FK, all assembly modes, workspace, singularity, leg interference
    "kinematics": (
        "kinematics",
        "workspace",
        "singularity",
        "forward_kinematics",
        "assembly_modes",
        "study_solver",
        "interference",
    ),
    # the Pinocchio model with its loop closures (and its MuJoCo counterpart, and coal's cross-check)
    "model": ("model", "mjcf", "collision"),
    # M, G, g, the eq. (2) feedforward, the Newton-Euler oracle, the 1-DOF example
    "dynamics": ("dynamics", "newton_euler", "isolation_1dof"),
    # the control laws, the sensors and the state estimator
    "control": (
        "control",
        "sensors",
        "estimation",
        "estimation.filter",
        "estimation.model",
        "estimation.rig",
        "estimation.sensors",
    ),
    # motions, the constrained forward-dynamics plant, the closed loop and its results
    "simulation": ("trajectories", "simulation", "batch_simulation", "result_io"),
    # the paper's studies and everything built from many runs
    "studies": (
        "studies",
        "batch_studies",
        "ladder",
        "study_command",
        "frequency_response",
        "envelope",
        "estimation.__main__",
        "identification.*",
        "sweeps.*",
    ),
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


def _nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if __name__ == "__main__":``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(c for c in ast.iter_child_nodes(node) if not _is_main_guard(c))


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The package modules ``path`` imports (``from X import Y`` counts ``X.Y`` when that is a module)."""
    name = _module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    package = [p for p in package if p]
    found = set()
    for node in _nodes(ast.parse(path.read_text(encoding="utf-8"))):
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


def _graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {m: _imports(p, set(paths)) for m, p in paths.items()}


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
    graph = _graph()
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
