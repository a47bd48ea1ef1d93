"""The project's own promises: README's commands are what CI runs, and the main job works."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import hexapod_pin
from hexapod_pin.__main__ import main

ROOT = Path(__file__).resolve().parent.parent


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Two commands", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```sh\n(.+?)\n```", section, flags=re.S)


def test_readme_has_exactly_two_commands_and_ci_runs_the_second():
    commands = _readme_commands()
    assert len(commands) == 2
    assert "python -m hexapod_pin" in commands[0]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert commands[1] in ci, ".ci/run must run README's test command exactly"


def test_main_job_prints_the_home_summary_and_a_short_study(capsys):
    assert main(["--duration", "0.9"]) == 0
    out = capsys.readouterr().out
    assert "leg lengths b [m]" in out and "cond(J_p)" in out and "pose error" in out
    assert "isolation: alpha" in out and "paper: 42-59 dB" in out


def test_main_job_reads_a_design_file(capsys):
    assert main([str(ROOT / "urdf" / "reference_design.toml"), "--duration", "0"]) == 0
    assert "'reference'" in capsys.readouterr().out


def test_public_names_exist():
    for name in (
        "HexapodDesign",
        "inverse_kinematics",
        "platform_jacobian",
        "forward_kinematics",
        "rotation_matrix",
        "HexapodError",
        "WorkspaceError",
        "SingularityError",
        "ConvergenceError",
    ):
        assert name in hexapod_pin.__all__ and hasattr(hexapod_pin, name)


@pytest.mark.parametrize("name", ["WorkspaceError", "SingularityError", "InputError", "DesignError"])
def test_value_errors(name):
    cls = getattr(hexapod_pin, name)
    assert issubclass(cls, hexapod_pin.HexapodError) and issubclass(cls, ValueError)


@pytest.mark.parametrize("name", ["ConvergenceError", "AssemblyModeError"])
def test_runtime_errors(name):
    cls = getattr(hexapod_pin, name)
    assert issubclass(cls, hexapod_pin.HexapodError) and issubclass(cls, RuntimeError)


def test_readme_tour_runs():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    tour = text.split("## A short tour", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.+?)\n```", tour, flags=re.S)
    assert blocks
    namespace: dict = {}
    exec(compile("\n".join(blocks), "README.md", "exec"), namespace)
    assert namespace["legs"].b.shape == (6,) and namespace["J_p"].shape == (6, 6)
    assert abs(namespace["fk"].pose - namespace["pose"]).max() < 1e-10


def test_every_subpackage_is_installed():
    """A non-editable install ships only the packages pyproject.toml lists: every folder with an __init__.py."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "hexapod_pin").rglob("__init__.py")}
    assert listed == found


def test_version_is_one_number():
    """``pyproject.toml``'s version is the package's ``__version__`` (stored in every manifest and sweep store)."""
    import tomllib

    import hexapod_pin

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["version"] == hexapod_pin.__version__


def test_a_user_controller_needs_only_the_package_namespace():
    """The extension points are exported: a controller, a sensor model and a motion written against
    ``hexapod_pin`` alone run in the closed loop (a PD law about the reference through the internal model)."""
    import numpy as np

    import hexapod_pin as hp

    class SoftHold(hp.Controller):
        name = "soft hold"

        def __init__(self, model: hp.InternalModel) -> None:
            super().__init__(model, rate=500.0)
            self.inner = hp.StabilizationTracking(model, hp.pd_gains(5.0), rate=500.0)

        def update(self, m: hp.Measurement, ref: hp.Reference) -> np.ndarray:
            return self.inner.update(m, ref)

    seen = []

    def sensors(m: hp.Measurement) -> hp.Measurement:
        seen.append(m.t)
        return m

    design = hp.HexapodDesign.default()
    plant = hp.Plant(design)
    result = hp.simulate(
        plant, SoftHold(hp.InternalModel(design)), duration=0.05, base=hp.FixedPose(np.zeros(6)), sensors=sensors
    )
    assert isinstance(result, hp.SimulationResult) and len(seen) == 26 and np.allclose(seen, result.t)  # 0 to 50 ms
    assert np.max(np.abs(result.pose[:, :3] - design.home_pose[:3])) < 1e-6
    sample = hp.FixedPose(design.home_pose).sample(np.array([0.0, 0.1]))
    assert isinstance(sample, hp.MotionSample) and issubclass(hp.FixedPose, hp.Motion)
    for name in ("ImuSensors", "PredictiveSensors", "PDGains", "WorkspaceReport", "SingularityReport",
                 "LegKinematics", "LegInterferenceError"):  # fmt: skip
        assert name in hp.__all__


def test_one_rule_for_results():
    """Issue 12's rule for results, applied to every exported function: one quantity comes back as an array (or a
    float), several as a named type (a dataclass, or a NamedTuple where callers unpack) whose fields the
    docstring describes; never a bare tuple, list or dict. Constructors return their class."""
    import dataclasses
    import inspect
    import typing
    from pathlib import Path

    import numpy as np

    import hexapod_pin

    bad = []
    for name in hexapod_pin.__all__:
        fn = getattr(hexapod_pin, name)
        if not inspect.isfunction(fn):
            continue
        hint = typing.get_type_hints(fn).get("return")
        ok = (
            hint in (np.ndarray, float, Path)
            or (inspect.isclass(hint) and dataclasses.is_dataclass(hint))
            or (inspect.isclass(hint) and issubclass(hint, tuple) and hasattr(hint, "_fields"))
            or (inspect.isclass(hint) and hint.__module__.startswith("hexapod_pin"))
            or hint == (float | np.ndarray)
        )
        if not ok:
            bad.append(f"{name} -> {hint}")
    assert not bad, bad


def test_one_spindle_default():
    """Every signature with a ``spindle`` parameter that builds a model (the model, the plant, the internal model, and
    any other) defaults to the one :data:`~hexapod_pin.model.tree.DEFAULT_SPINDLE`, and no module writes a Pinocchio
    spindle variant as a literal default; the viewer and the collision model, which show the URDF, ask for ``"mimic"``
    by name. (The MJCF's own variants, ``"equality"`` and ``"armature"`` of MuJoCo, which has no helical joint, are
    another set.)"""
    import ast
    import inspect

    from hexapod_pin.control.controllers import InternalModel
    from hexapod_pin.model.hexapod_model import HexapodModel
    from hexapod_pin.model.tree import DEFAULT_SPINDLE, SPINDLE_VARIANTS
    from hexapod_pin.simulation.plant import Plant

    assert DEFAULT_SPINDLE == "helical" and DEFAULT_SPINDLE in SPINDLE_VARIANTS
    for cls in (HexapodModel, Plant, InternalModel):
        assert inspect.signature(cls.__init__).parameters["spindle"].default == DEFAULT_SPINDLE, cls
    assert HexapodModel(hexapod_pin.HexapodDesign.default()).spindle == DEFAULT_SPINDLE
    literal = []
    for path in sorted(Path(hexapod_pin.__file__).parent.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.arguments):
                names = [a.arg for a in node.posonlyargs + node.args]
                pos = list(zip(names[len(names) - len(node.defaults) :], node.defaults, strict=True))
                kw = [(a.arg, d) for a, d in zip(node.kwonlyargs, node.kw_defaults, strict=True) if d is not None]
                for n, d in pos + kw:
                    if n == "spindle" and isinstance(d, ast.Constant) and d.value in SPINDLE_VARIANTS:
                        literal.append(f"{path.name}:{d.lineno}")
    assert literal == [], f"spindle defaults written as literals: {literal}"
