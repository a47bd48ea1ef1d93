"""One sample's results whose fields are views of a compiled row (:mod:`hexapod_pin._row_results`): the values are
the full path's, and to a user the result is its dataclass (fields, ``asdict``, ``replace``, ``repr``, copies and
pickles, which come back as the plain dataclass)."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

import hexapod_pin as hp
from hexapod_pin.kinematics.workspace import LIMITS

DESIGN = hp.HexapodDesign.default()
NUDGE = np.array([0.01, -0.02, 0.015, 0.03, -0.02, 0.04])
BASE = np.array([0.002, -0.001, 0.003, 0.01, 0.0, -0.02])


def _fields(rep) -> dict:
    return {f.name: getattr(rep, f.name) for f in dataclasses.fields(hp.WorkspaceReport)}


@pytest.mark.parametrize("base", [None, BASE])
@pytest.mark.parametrize("call", [hp.check_pose, hp.workspace_margins])
def test_one_pose_report_is_the_batch_row(call, base) -> None:
    """One pose's report equals row 0 of the same pose as a batch of one, field for field and bit for bit, with the
    shapes of a pose without a batch axis (0-d scalars)."""
    pose = DESIGN.home_pose + NUDGE
    one = call(DESIGN, pose, base)
    batch = hp.workspace_margins(DESIGN, pose[None], None if base is None else base[None])
    assert isinstance(one, hp.WorkspaceReport)
    for name, value in _fields(one).items():
        row = getattr(batch, name)[0]
        assert type(value) is np.ndarray and value.shape == row.shape and value.dtype == row.dtype, name
        assert np.array_equal(value, row), name
    assert bool(one.inside) and one.limiting_names() == LIMITS[int(one.limiting)]


def test_read_only_home_pose_and_shapes() -> None:
    """The design's read-only home pose takes the one-pose path too (the report equals the full path's); a pose of
    shape ``(1, 6)`` keeps its batch axis; a pose outside still raises the named error."""
    home = DESIGN.home_pose
    assert not home.flags.writeable
    rep = hp.check_pose(DESIGN, home)
    assert np.array_equal(rep.b, hp.inverse_kinematics(DESIGN, home).b) and rep.margin.shape == ()
    assert hp.check_pose(DESIGN, home[None]).b.shape == (1, 6)
    far = home + np.array([0.0, 0.0, 1.0, 0, 0, 0])
    with pytest.raises(hp.WorkspaceError, match="stroke"):
        hp.check_pose(DESIGN, far)
    with pytest.raises(hp.InputError):
        hp.check_pose(DESIGN, home + np.array([0, 0, 0, 1e200, 0, 0]))
    with pytest.raises(hp.InputError):
        hp.check_pose(DESIGN, home + np.array([0, 0, 0, np.nan, 0, 0]))


def test_the_one_pose_path_refuses_values_beyond_the_magnitude_limit() -> None:
    """A pose whose angle is beyond ``MAX_MAGNITUDE`` (1e150) but whose rotation (a finite angle's sine and cosine)
    puts it inside the workspace gets the full path's ``InputError``, not a report: the one-pose path screens the
    values as the full path does (the raw margins kernel, which does not, finds these poses inside)."""
    from hexapod_pin._kernels.layout import WM_MARGIN, WM_SIZE
    from hexapod_pin._kernels.margins import margins_batch
    from hexapod_pin.kinematics.inverse import design_constants

    inside = []
    for k in range(400):
        pose = DESIGN.home_pose.copy()
        pose[5] = 3.0e200 * (1.0 + 1e-3 * k)
        f, i = np.empty((1, WM_SIZE)), np.empty((1, 8), dtype=np.int64)
        margins_batch(pose[None].copy(), np.zeros((0, 6)), design_constants(DESIGN), f, i, False)
        if f[0, WM_MARGIN] > 0.0:
            inside.append(pose)
    assert len(inside) >= 5
    for pose in inside:
        with pytest.raises(hp.InputError, match="pose"):
            hp.check_pose(DESIGN, pose)
        with pytest.raises(hp.InputError, match="base_pose"):
            hp.check_pose(DESIGN, DESIGN.home_pose, pose - DESIGN.home_pose)


def test_the_report_behaves_as_its_dataclass() -> None:
    """``asdict``, ``replace``, ``repr``, ``copy``, ``deepcopy`` and ``pickle`` of a one-pose report: the plain
    dataclass's behaviour and values (a copy or a pickle is a :class:`WorkspaceReport` itself); the fields are
    frozen, and an unknown attribute is an ``AttributeError`` naming the dataclass."""
    rep = hp.check_pose(DESIGN, DESIGN.home_pose + NUDGE)
    values = _fields(rep)
    d = dataclasses.asdict(rep)
    assert d.keys() == values.keys() and all(np.array_equal(d[k], v) for k, v in values.items())
    assert repr(rep).startswith("WorkspaceReport(b=array(")
    assert repr(rep) == repr(hp.WorkspaceReport(**values))
    for other in (copy.copy(rep), copy.deepcopy(rep), pickle.loads(pickle.dumps(rep))):
        assert type(other) is hp.WorkspaceReport
        assert all(np.array_equal(getattr(other, k), v) for k, v in values.items())
    moved = dataclasses.replace(rep, margin=np.array(0.5))
    assert float(moved.margin) == 0.5 and np.array_equal(moved.b, rep.b)
    with pytest.raises(dataclasses.FrozenInstanceError):
        rep.margin = np.array(0.0)  # type: ignore[misc]
    for name in ("anything", "_row"):  # frozen for every name, as the dataclass
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(rep, name, 1)
        with pytest.raises(dataclasses.FrozenInstanceError):
            delattr(rep, name)
    with pytest.raises(AttributeError, match="'WorkspaceReport' object has no attribute 'nope'"):
        rep.nope  # noqa: B018
    fresh = hp.check_pose(DESIGN, DESIGN.home_pose + NUDGE)
    assert set(values) <= set(dir(fresh))  # before any field is read
    plain = hp.WorkspaceReport(**_fields(fresh))
    assert fresh == plain and plain == fresh  # by the fields (the same arrays), as the dataclass
    assert rep == copy.copy(rep) and copy.copy(rep) == rep  # the same arrays, as the dataclass's copies
    with pytest.raises(TypeError):
        hash(rep)
    empty = object.__new__(type(rep))  # no row: no field, an AttributeError (hasattr and getattr work)
    assert not hasattr(empty, "b") and getattr(empty, "margin", None) is None
    assert pickle.dumps(rep).count(b"_row_results") == 0  # a pickle names the public dataclass only


def test_the_single_sample_dynamics_result() -> None:
    """The inverse dynamics of one sample: a :class:`DynamicsResult` with the batch axis of one, whose fields are
    the batch path's (a batch of two, the sample twice) to round-off; its copies and pickles are plain
    :class:`DynamicsResult` with the same values, and ``J_p^T F = M A + G + g`` holds on its fields."""
    hm = hp.HexapodModel(DESIGN)
    rng = np.random.default_rng(3)
    pose = DESIGN.home_pose + NUDGE
    twist, acc = rng.uniform(-0.2, 0.2, 6), rng.uniform(-2.0, 2.0, 6)
    one = hp.inverse_dynamics(hm, pose, twist, acc)
    two = hp.inverse_dynamics(hm, np.stack([pose, pose]), np.stack([twist, twist]), np.stack([acc, acc]))
    assert isinstance(one, hp.DynamicsResult) and type(one) is not hp.DynamicsResult
    for f in dataclasses.fields(hp.DynamicsResult):
        value, batch = getattr(one, f.name), getattr(two, f.name)
        assert value.shape == (1,) + batch.shape[1:], f.name
        scale = max(1.0, float(np.max(np.abs(batch))))
        assert np.max(np.abs(value[0] - batch[0])) <= 1e-12 * scale, f.name
    rhs = one.M[0] @ acc + one.G[0] + one.g[0]
    assert np.max(np.abs(one.J_p[0].T @ one.F[0] - rhs)) <= 1e-10 * np.max(np.abs(rhs))
    assert np.array_equal(one.servo_moments, DESIGN.pitch * one.F)
    for other in (copy.deepcopy(one), pickle.loads(pickle.dumps(one))):
        assert type(other) is hp.DynamicsResult
        assert all(np.array_equal(getattr(other, f.name), getattr(one, f.name)) for f in dataclasses.fields(other))
    assert repr(one).startswith("DynamicsResult(F=array(")


@pytest.mark.parametrize(("spindle", "moving_base"), [("helical", True), ("mimic", True), ("helical", False)])
@pytest.mark.parametrize("n", [3, 20, 300], ids=["loop", "parallel rnea", "two chunks"])
def test_forward_dynamics_single_equals_batch_bit_for_bit(spindle, moving_base, n) -> None:
    """The forward dynamics of one sample is the batch's formula (``platform_forward``) on the same tree terms: a
    batch (below and above the parallel ``rnea``'s size, and over two of the batch's chunks of 256) equals its
    samples one by one, bit for bit, with and without base motion, on a fixed base too (whose gravity now comes
    from ``rnea`` alone); and it inverts the inverse dynamics."""
    hm = hp.HexapodModel(DESIGN, spindle=spindle, moving_base=moving_base)
    rng = np.random.default_rng(5)
    P = DESIGN.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.01, 0.01, 0.01, 0.03, 0.03, 0.03]
    V, T = rng.uniform(-0.1, 0.1, (n, 6)), rng.uniform(-1, 1, (n, 6))
    moving = (rng.uniform(-1, 1, (n, 6)) * 0.003, 0.5 * V, rng.uniform(-1, 1, (n, 6)))
    for base in ((), moving) if moving_base else ((),):
        batch = hp.forward_dynamics(hm, P, V, T, *base)
        single = np.concatenate([hp.forward_dynamics(hm, P[k], V[k], T[k], *(x[k] for x in base)) for k in range(n)])
        assert np.array_equal(batch, single)
        back = hp.inverse_dynamics(hm, P, V, batch, *base).servo_moments
        assert np.max(np.abs(back - T)) <= 1e-9 * np.max(np.abs(T))


def test_the_workspace_bounds_the_condition_number_of_J_p() -> None:
    """``HexapodModel.workspace_cond_bound`` (which lets the single-sample forward dynamics skip its singular-``J_p``
    check when the workspace is checked) bounds the 2-norm condition number of ``J_p`` at every pose that
    ``check_pose`` accepts (numpy's SVD), for the reference and a design with a loose condition limit."""
    rng = np.random.default_rng(30)
    for design in (DESIGN, DESIGN.replace(max_condition_number=1e4, u_joint_limit=1.5, spherical_joint_limit=1.5)):
        hm = hp.HexapodModel(design)
        poses = design.home_pose + rng.uniform(-1, 1, (400, 6)) * [0.1, 0.1, 0.08, 0.6, 0.6, 0.6]
        inside = poses[hp.workspace_margins(design, poses).inside]
        assert len(inside) > 20
        cond = np.linalg.cond(hp.platform_jacobian(design, inside))
        assert np.all(cond <= hm.workspace_cond_bound) and hm.workspace_cond_bound < 1e8


def test_read_only_inputs_take_the_single_sample_path_bit_for_bit() -> None:
    """Read-only inputs (a design's ``home_pose``, frozen arrays) give the single calls exactly what writable copies
    give (the fast path copies them, ``_checks.one_sample``), and the compiled calls see only writable arrays: no
    read-only specialisation of the single-sample kernels is compiled."""
    from hexapod_pin._kernels.projections import platform_forward
    from hexapod_pin._kernels.single_sample import single_sample_state, single_sample_terms

    hm = hp.HexapodModel(DESIGN)
    rng = np.random.default_rng(9)
    twist, acc = rng.uniform(-0.1, 0.1, 6), rng.uniform(-1.0, 1.0, 6)
    frozen = [np.array(x) for x in (DESIGN.home_pose, twist, acc, BASE, 0.5 * twist, acc)]
    for x in frozen:
        x.flags.writeable = False
    pose_r, twist_r, acc_r, base_r, btw_r, bacc_r = frozen
    for base in ((), (BASE, 0.5 * twist, acc)):
        base_r_ = (base_r, btw_r, bacc_r) if base else ()
        args = (DESIGN.home_pose.copy(), twist, acc, *base)
        one, ro = hp.inverse_dynamics(hm, *args), hp.inverse_dynamics(hm, pose_r, twist_r, acc_r, *base_r_)
        assert all(np.array_equal(getattr(one, f.name), getattr(ro, f.name)) for f in dataclasses.fields(one))
        assert np.array_equal(hp.forward_dynamics(hm, *args), hp.forward_dynamics(hm, pose_r, twist_r, acc_r, *base_r_))
        assert np.array_equal(hp.mass_matrix(hm, args[0]), hp.mass_matrix(hm, pose_r))
    for kernel in (single_sample_state, single_sample_terms, platform_forward):
        assert not any("readonly" in str(sig) for sig in kernel.signatures), kernel
