"""A headless 3D viewer of the hexapod in the browser: meshcat, fed by Pinocchio's ``MeshcatVisualizer``.

The scene is the visual geometry of the generated URDF (:func:`hexapod_pin.description.urdf.urdf_string`, moving base):
the base disk, per leg a U-joint sphere, the motor, the spindle, the cylinder and its spherical-joint sphere, the
platform disk and the payload box, in the URDF's materials. meshcat's world frame is {I} (``z`` up).

Scene paths (under meshcat's root ``/meshcat``):

=========================  =====================================================================
``pinocchio/visuals/...``  the robot, one node per URDF visual (``base_0``, ``leg0_cylinder_0``, ...)
``overlays/tcp_frame``     the TCP triad (:meth:`HexapodViewer.draw_tcp_frame`)
``overlays/paths/NAME``    polylines (:meth:`HexapodViewer.draw_path`, :meth:`~HexapodViewer.draw_base_motion`)
=========================  =====================================================================

``HexapodViewer()`` starts meshcat's own server (a subprocess serving ``http://127.0.0.1:7000/static/`` or the
next free port) and prints its URL; it needs no display and opens no browser unless ``open=True``. Pass
``zmq_url`` to use a ``meshcat-server`` that is already running instead. A page opened on :attr:`url` shows the
live scene; :meth:`HexapodViewer.export_html` writes a self-contained static page (the three.js viewer and the
scene in one file) of the current scene, or of an animation of a
:class:`~hexapod_pin.simulation.results.SimulationResult` on its own time base.
"""

from __future__ import annotations

import base64
import math
import re
import time
from pathlib import Path
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation
from meshcat.commands import SetAnimation
from pinocchio.visualize import MeshcatVisualizer

from ._checks import as_array, as_positive
from .description.urdf import urdf_string
from .design.hexapod import HexapodDesign
from .errors import InputError
from .model.hexapod_model import HexapodModel
from .rotations import rotation_matrix

#: meshcat node of the robot (Pinocchio's ``rootNodeName``).
ROBOT_NODE = "pinocchio"
#: meshcat node of the overlays (TCP frame, paths).
OVERLAY_NODE = "overlays"
#: Default camera position in {I} [m], looking at the origin of {I}.
CAMERA_POSITION = (1.5, -1.1, 1.2)

_COMMAND_RE = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)')


def pose_matrix(pose: object, name: str = "pose") -> np.ndarray:
    """The homogeneous transform ``(4, 4)`` of a pose ``(x, y, z, alpha, beta, gamma)`` in {I}."""
    p = _pose(pose, name)
    T = np.eye(4)
    T[:3, :3] = rotation_matrix(p[3:])
    T[:3, 3] = p[:3]
    return T


def scene_commands(html: str) -> list[dict[str, Any]]:
    """The meshcat commands (decoded msgpack dicts) embedded in a static page from :meth:`HexapodViewer.static_html`.

    A test and debugging aid: ``[c for c in scene_commands(html) if c["type"] == "set_transform"]`` lists what the
    page places where (``c["path"]``, ``c["matrix"]``: 16 floats, column-major).
    """
    return [umsgpack.unpackb(base64.b64decode(b)) for b in _COMMAND_RE.findall(html)]


def _pose(pose: object, name: str) -> np.ndarray:
    p = as_array(pose, name, (6,))
    if p.shape != (6,):
        raise InputError(f"{name}: expected one pose of shape (6,), got {p.shape}")
    return p


def _command_script(command: dict[str, Any]) -> str:
    data = base64.b64encode(umsgpack.packb(command)).decode("ascii")
    return (
        f'fetch("data:application/octet-binary;base64,{data}")\n'
        "    .then(res => res.arrayBuffer())\n"
        "    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));\n"
    )


class HexapodViewer:
    """The hexapod in meshcat, posed by platform (and base) poses in {I}.

    Args:
        design: the hexapod; the reference design if ``None``.
        open: open the page in the system's web browser (needs one).
        zmq_url: the ZeroMQ address of a running ``meshcat-server``; ``None`` starts meshcat's own server on
            127.0.0.1 (closed by :meth:`close`).

    Attributes:
        design: the design shown; hexapod: its :class:`~hexapod_pin.model.hexapod_model.HexapodModel` (mimic spindles,
            moving base); viz: Pinocchio's ``MeshcatVisualizer`` (``viz.visual_model``, ``viz.visual_data.oMg``);
            viewer: the ``meshcat.Visualizer``; url: the web address of the live page.
    """

    def __init__(self, design: HexapodDesign | None = None, *, open: bool = False, zmq_url: str | None = None):
        self.design = HexapodDesign.default() if design is None else design
        self.hexapod = HexapodModel(self.design, spindle="mimic", moving_base=True)
        urdf = urdf_string(self.design, moving_base=True)
        model = self.hexapod.model
        visual_model = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.VISUAL)
        # The viewer draws the visual geometry only: the URDF's collision capsules (the leg-interference check) would
        # be sent to the browser, hidden, and grow an exported page by 70 %.
        collision_model = pin.GeometryModel()
        self._owns_server = zmq_url is None
        self.viewer = meshcat.Visualizer(zmq_url=zmq_url)  # prints the URL
        self.url: str = self.viewer.url()
        self._closed = False
        try:
            self.viz = MeshcatVisualizer(model, collision_model, visual_model)
            self.viz.initViewer(viewer=self.viewer, open=False)
            self.viz.loadViewerModel(rootNodeName=ROBOT_NODE)
            self._tcp_frame_length: float | None = None
            self.pose = self.design.home_pose.copy()
            self.base_pose = np.zeros(6)
            self.set_camera(CAMERA_POSITION)
            self.show_pose(self.pose)
            if open:
                self.viewer.open()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Stop the meshcat server this viewer started (idempotent); a server given by ``zmq_url`` keeps running."""
        if self._closed:
            return
        self._closed = True
        window = self.viewer.window
        proc = getattr(window, "server_proc", None)
        if self._owns_server and proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()
        window.zmq_socket.close(linger=0)

    def __enter__(self) -> HexapodViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"HexapodViewer({self.design.name!r}, url={self.url!r})"

    # ------------------------------------------------------------------ scene
    def configuration(self, pose: object, base_pose: object | None = None) -> np.ndarray:
        """The tree configuration ``(nq,)`` shown for a platform pose and a base pose (``None``: at rest)."""
        p = _pose(pose, "pose")
        z = np.zeros(6) if base_pose is None else _pose(base_pose, "base_pose")
        return self.hexapod.configuration(p, z)[0]

    def show_pose(self, pose: object, base_pose: object | None = None) -> None:
        """Place the robot at a platform pose ``(6,)`` in {I} [m, rad], the base at ``base_pose`` (``None``: rest)."""
        q = self.configuration(pose, base_pose)
        self.pose = np.asarray(pose, dtype=float).copy()
        self.base_pose = np.zeros(6) if base_pose is None else np.asarray(base_pose, dtype=float).copy()
        self.viz.display(q)
        if self._tcp_frame_length is not None:
            self.viewer[f"{OVERLAY_NODE}/tcp_frame"].set_transform(pose_matrix(self.pose))

    def platform_transform(self) -> np.ndarray:
        """The platform's placement ``(4, 4)`` in {I} as last sent to meshcat: the TCP frame {M}."""
        gid = self.viz.visual_model.getGeometryId("platform_0")
        geom = self.viz.visual_model.geometryObjects[gid]
        return (self.viz.visual_data.oMg[gid] * geom.placement.inverse()).homogeneous

    def set_robot_visible(self, visible: bool = True) -> None:
        """Show or hide the robot (the overlays stay)."""
        self.viewer[ROBOT_NODE].set_property("visible", bool(visible))

    def set_camera(self, position: object = CAMERA_POSITION, zoom: float | None = None) -> None:
        """Put the camera at ``position`` (3,) in {I} [m], looking at the origin of {I}; optionally zoom."""
        x, y, z = as_array(position, "position", (3,)).reshape(3)
        cam = self.viewer["/Cameras/default/rotated/<object>"]
        cam.set_property("position", [float(x), float(z), float(-y)])  # three.js camera frame: y up
        if zoom is not None:
            cam.set_property("zoom", as_positive(zoom, "zoom"))

    def draw_tcp_frame(self, pose: object | None = None, length: float = 0.1) -> None:
        """A triad (x red, y green, z blue) of ``length`` [m] at the TCP of ``pose`` (default: the pose shown).

        It follows the platform in :meth:`show_pose` and :meth:`animate`.
        """
        length = as_positive(length, "length")
        T = pose_matrix(self.pose if pose is None else pose)
        node = self.viewer[f"{OVERLAY_NODE}/tcp_frame"]
        node.set_object(mg.triad(length))
        node.set_transform(T)
        self._tcp_frame_length = length

    def draw_path(self, points: object, name: str = "reference", color: int = 0x2266DD) -> None:
        """A polyline through ``points`` ``(K, 3)`` in {I} [m] (K >= 2), at ``overlays/paths/NAME``."""
        pts = as_array(points, "points", (3,))
        if pts.ndim != 2 or pts.shape[0] < 2:
            raise InputError(f"points: expected shape (K, 3) with K >= 2, got {pts.shape}")
        if not name or "/" in name:
            raise InputError(f"name: expected a non-empty name without '/', got {name!r}")
        line = mg.Line(
            mg.PointsGeometry(np.ascontiguousarray(pts.T, dtype=np.float32)),
            mg.LineBasicMaterial(color=int(color), linewidth=2),
        )
        self.viewer[f"{OVERLAY_NODE}/paths/{name}"].set_object(line)

    def draw_base_motion(
        self, base_poses: object, name: str = "base", color: int = 0xDD6622, point: object | None = None
    ) -> None:
        """The trace of a point fixed to the base for base poses ``(K, 6)`` in {I}.

        Args:
            point: the traced point in {B} [m]; ``None``: the base origin (translation only). A point on the
                border, such as ``design.base_anchors[0]``, shows the base's rotation too.
        """
        z = as_array(base_poses, "base_poses", (6,))
        if z.ndim != 2:
            raise InputError(f"base_poses: expected shape (K, 6), got {z.shape}")
        p = np.zeros(3) if point is None else as_array(point, "point", (3,)).reshape(3)
        trace = z[:, :3] + rotation_matrix(z[:, 3:]) @ p
        if trace.shape[0] == 1:
            trace = np.repeat(trace, 2, axis=0)
        self.draw_path(trace, name=name, color=color)

    def delete_overlays(self) -> None:
        """Remove the TCP frame and all paths."""
        self.viewer[OVERLAY_NODE].delete()
        self._tcp_frame_length = None

    # ------------------------------------------------------------------ animations
    def animate(self, result: Any, speed: float = 1.0, frame_rate: float = 30.0, path: bool = True) -> None:
        """Play a :class:`~hexapod_pin.simulation.results.SimulationResult` in the live scene on its own time base.

        The wall-clock duration is ``(t[-1] - t[0]) / speed``: each displayed frame shows the state interpolated at
        the current simulated time (frames are dropped if the scene cannot keep up with ``frame_rate``). With
        ``path``, the reference path of the TCP and the base's trace are drawn first.
        """
        speed = as_positive(speed, "speed")
        frame_rate = as_positive(frame_rate, "frame_rate")
        t, pose, base, ref = _result_arrays(result)
        if path:
            self._draw_result_paths(ref, base)
        t0 = float(t[0])
        start = time.perf_counter()
        stop = start + (float(t[-1]) - t0) / speed  # the wall-clock end of the playback
        k = 0
        while (now := time.perf_counter()) < stop:
            self.show_pose(*_sample(t, pose, base, t0 + (now - start) * speed))
            k += 1
            delay = min(start + k / frame_rate, stop) - time.perf_counter()  # to the next frame tick
            if delay > 0.0:
                time.sleep(delay)
        self.show_pose(pose[-1], base[-1])

    def animation(self, result: Any, frame_rate: float = 30.0) -> Animation:
        """A meshcat ``Animation`` of ``result``: keyframes at ``frame_rate`` [1/s] on the result's time base."""
        frame_rate = as_positive(frame_rate, "frame_rate")
        t, pose, base, _ = _result_arrays(result)
        n = max(1, math.floor((t[-1] - t[0]) * frame_rate + 1e-9) + 1)
        taus = t[0] + np.arange(n) / frame_rate
        poses = np.column_stack([np.interp(taus, t, pose[:, j]) for j in range(6)])
        bases = np.column_stack([np.interp(taus, t, base[:, j]) for j in range(6)])
        qs = self.hexapod.configuration(poses, bases)
        anim = Animation(default_framerate=frame_rate)
        viz = self.viz
        model, data = viz.model, pin.Data(viz.model)
        gmodel, gdata = viz.visual_model, pin.GeometryData(viz.visual_model)
        names = [viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in gmodel.geometryObjects]
        for k in range(n):
            pin.forwardKinematics(model, data, qs[k])
            pin.updateGeometryPlacements(model, data, gmodel, gdata)
            with anim.at_frame(self.viewer, k) as frame:
                for i, name in enumerate(names):
                    frame[name].set_transform(gdata.oMg[i].homogeneous)
                if self._tcp_frame_length is not None:
                    frame[f"{OVERLAY_NODE}/tcp_frame"].set_transform(pose_matrix(poses[k]))
        return anim

    def animation_html(self, result: Any, frame_rate: float = 30.0, repetitions: int = 1) -> str:
        """A self-contained static page of the current scene that plays an animation of ``result``.

        The reference path and base trace are drawn first; the animation plays on load (``repetitions`` times)
        and can be replayed from the page's Animations controls. The live scene gets the paths but no animation.
        """
        _, _, base, ref = _result_arrays(result)
        self._draw_result_paths(ref, base)
        anim = self.animation(result, frame_rate)
        command = SetAnimation(anim, play=True, repetitions=int(repetitions)).lower()
        return _insert_command(self.static_html(), command)

    def _draw_result_paths(self, ref: np.ndarray, base: np.ndarray) -> None:
        self.draw_path(ref[:, :3] if ref.shape[0] > 1 else np.repeat(ref[:, :3], 2, axis=0), name="reference")
        self.draw_base_motion(base, name="base")

    # ------------------------------------------------------------------ export
    def static_html(self) -> str:
        """meshcat's self-contained static page of the current scene (the viewer's JavaScript included)."""
        return self.viewer.static_html()

    def export_html(self, path: str | Path, result: Any | None = None, frame_rate: float = 30.0) -> Path:
        """Write :meth:`static_html` (or :meth:`animation_html` of ``result``) to ``path`` (atomically: a failed
        export leaves an older page untouched); return the path."""
        from .atomic_io import atomic_write

        html = self.static_html() if result is None else self.animation_html(result, frame_rate)
        return atomic_write(Path(path), html)

    def jupyter_cell(self, height: int = 400) -> Any:
        """The live page in an inline iframe for a notebook cell (meshcat's ``jupyter_cell``); last in the cell."""
        return self.viewer.jupyter_cell(height=height)


def _result_arrays(result: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    try:
        t = np.asarray(result.t, dtype=float)
        arrays = [result.pose, result.base_pose, result.reference]
    except AttributeError as e:
        raise InputError(f"result: expected a SimulationResult (t, pose, base_pose, reference), got {result!r}") from e
    t = as_array(t, "result.t", ())
    if t.ndim != 1 or t.size < 1:
        raise InputError(f"result.t: expected shape (K,) with K >= 1, got {t.shape}")
    if t.size > 1 and np.any(np.diff(t) <= 0.0):
        raise InputError("result.t: times must increase")
    out = []
    for name, a in zip(("pose", "base_pose", "reference"), arrays, strict=True):
        a = as_array(a, f"result.{name}", (6,))
        if a.shape != (t.size, 6):
            raise InputError(f"result.{name}: expected shape ({t.size}, 6), got {a.shape}")
        out.append(a)
    return t, out[0], out[1], out[2]


def _sample(t: np.ndarray, pose: np.ndarray, base: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Pose and base pose linearly interpolated at time ``tau``."""
    k = int(np.clip(np.searchsorted(t, tau, side="right") - 1, 0, t.size - 1))
    if k >= t.size - 1:
        return pose[-1], base[-1]
    w = (tau - t[k]) / (t[k + 1] - t[k])
    return pose[k] + w * (pose[k + 1] - pose[k]), base[k] + w * (base[k + 1] - base[k])


def _insert_command(html: str, command: dict[str, Any]) -> str:
    """Append one meshcat command to the command script of a static page."""
    start = html.find("var viewer = new MeshCat.Viewer(")
    end = html.find("</script>", start)
    if start < 0 or end < 0:
        raise RuntimeError("unexpected static HTML from meshcat: no viewer script found")
    return html[:end] + _command_script(command) + html[end:]


__all__ = ["CAMERA_POSITION", "OVERLAY_NODE", "ROBOT_NODE", "HexapodViewer", "pose_matrix", "scene_commands"]
