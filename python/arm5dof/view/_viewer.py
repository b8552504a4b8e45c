"""The viewer: a viser server showing one arm, its joints as sliders, its tool as a
gizmo to drag, and what :mod:`arm5dof.view._layers` draws around it.

A thin client of the library: every pose on screen is ``arm.fk_frames`` of the
configuration shown, every drag is one :meth:`~arm5dof.view._drag.ToolDrag.solve`.
Callbacks run on viser's threads; one re-entrant lock orders the updates.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import threading
import time
from typing import Any

import numpy as np
import numpy.typing as npt
import viser

from arm5dof import Arm, InputError, InputTypeError
from arm5dof.view import _colors, _layers
from arm5dof.view._arm import ArmDrawing
from arm5dof.view._drag import DragResult, ToolDrag
from arm5dof.view._geometry import display_scale, matrix_from_quat, quat_from_matrix, reach
from arm5dof.view._maps import MAX_VOXELS, cloud_of
from arm5dof.view._playback import Playback
from arm5dof.view._visuals import Visuals, arm_visuals

#: viser's own default port; the next free one is taken when it is busy.
DEFAULT_PORT = 8080


class Viewer:
    """A live 3-D view of an arm in the browser; see :func:`arm5dof.view.view`.

    Attributes:
        arm: the arm shown.
        server: the ``viser.ViserServer`` (for adding your own scene nodes).
        notes: what could not be drawn (unreadable mesh files, unknown obstacles).
        meshes_loaded: a ``threading.Event`` set once the link meshes are drawn;
            they are read after the first page has drawn its skeleton, or when
            this event is waited for.
    """

    def __init__(
        self,
        arm: Any,
        q: npt.ArrayLike | None = None,
        *,
        scene: Any = None,
        maps: Any = (),
        trajectory: Any = None,
        paths: Any = (),
        knots: npt.ArrayLike | None = None,
        bases: Any = (),
        color_by: str | None = None,
        max_voxels: int = MAX_VOXELS,
        port: int | None = None,
        host: str = "127.0.0.1",
    ) -> None:
        self.arm = _check_arm(arm)
        self._q = _check_q(arm, q)
        self._lock = threading.RLock()
        self._syncing = False
        self.notes: list[str] = []
        self._scale = display_scale(arm)
        self._size = reach(arm) * self._scale  # metres
        self.server = _server(host, _check_port(port))
        self._drag = ToolDrag(arm)
        self._pending: npt.NDArray[np.float64] | None = None
        self._solving = threading.Lock()
        self.last_drag: DragResult | None = None
        self._closed = False
        with self.server.atomic():
            self._build(scene, _as_list(maps), trajectory, _as_list(paths), knots, _as_list(bases),
                        color_by, max_voxels)  # fmt: skip
        self.set_q(self._q)
        self.meshes_loaded = _MeshesLoaded(self._start_visuals)
        self._visuals_thread: threading.Thread | None = None
        # viser calls a client connected once its page has drawn its first frame
        # (it reports its camera then): the meshes are read after that, because the
        # readers (trimesh, pycollada: pure Python, holding the GIL for seconds)
        # would slow the server sending the page its code and scene
        self.server.on_client_connect(lambda _client: self._start_visuals())

    def _start_visuals(self) -> None:
        """Starts the mesh reader, once."""
        with self._lock:
            if self._visuals_thread is None:
                self._visuals_thread = threading.Thread(target=self._load_visuals, daemon=True)
                self._visuals_thread.start()

    def _load_visuals(self) -> None:
        """Reads the link meshes and puts them in place of the skeleton: the page
        shows the skeleton at once and the meshes as soon as they are read."""
        try:
            visuals = arm_visuals(self.arm)
            with self._lock:
                if self._closed:  # closed while the meshes were read: nothing to show
                    return
                self._show_visuals(visuals)
        finally:
            self.meshes_loaded.set()

    def _show_visuals(self, visuals: Visuals) -> None:
        """Puts the meshes read in place of the skeleton (with the lock held)."""
        with self.server.atomic():
            self.drawing.add_visuals(self.server.scene, visuals)
            self.drawing.update(self._q)
        skipped = [f"mesh not drawn: {s}" for s in visuals.skipped]
        if skipped:
            self.notes += skipped
            self.server.gui.add_markdown("\n".join(f"- {n}" for n in skipped))

    # --- building ---

    def _build(
        self,
        scene: Any,
        maps: list[Any],
        trajectory: Any,
        paths: list[Any],
        knots: Any,
        bases: list[Any],
        color_by: str | None,
        max_voxels: int,
    ) -> None:
        s = self.server.scene
        s.set_up_direction("+z")
        # no environment map: its light probe takes the page tens of seconds to
        # prepare on a software renderer (a CI machine, a remote desktop)
        s.configure_environment_map(None)
        cell = _grid_cell(self._size)
        s.add_grid("/grid", width=4 * self._size, height=4 * self._size, cell_size=cell,
                   section_size=10 * cell)  # fmt: skip
        self.drawing = ArmDrawing(s, self.arm, self._scale, Visuals())
        self._build_target()
        self._build_joint_gui()
        self._build_layers(scene, maps, paths, knots, bases, color_by, max_voxels)
        self.playback = None if trajectory is None else Playback(self, trajectory, self.server.gui)
        if self.notes:
            self.server.gui.add_markdown("\n".join(f"- {n}" for n in self.notes))
        self._place_camera()

    def _build_target(self) -> None:
        s, size = self.server.scene, self.drawing.size
        self.target = s.add_transform_controls("/target", scale=0.2 * size, depth_test=False)
        self.target_marker = s.add_icosphere(
            "/target/marker", radius=0.03 * size, color=_colors.REACHED, opacity=0.8
        )
        # the remaining error of an unreachable target: tool -> target, in red
        self.error_line = s.add_line_segments(
            "/target_error", np.zeros((1, 2, 3), dtype=np.float32), _colors.UNREACHED,
            thickness=0.012 * size, visible=False,
        )  # fmt: skip
        self.target.on_update(self._on_target_event)

    def _build_joint_gui(self) -> None:
        gui = self.server.gui
        self.sliders = []
        with gui.add_folder("Joints"):
            for i, name in enumerate(self.arm.joint_names):
                lo, hi = _slider_range(self.arm, i)
                unit = "deg" if self.arm.kinds[i] == "R" else self.arm.length_unit
                value = _to_slider(self.arm, i, self._q[i])
                step = _round_step(hi - lo)
                slider = gui.add_slider(f"{name} ({unit})", min=lo, max=hi, step=step,
                                        initial_value=min(max(value, lo), hi))  # fmt: skip
                slider.on_update(self._slider_callback(i))
                self.sliders.append(slider)
        named = getattr(self.arm, "named_configurations", None) or {}
        #: the page's button of each of the arm's named configurations, by name
        self.named_buttons: dict[str, Any] = {}
        if named:
            with gui.add_folder("Named configurations"):
                for name in named:
                    button = gui.add_button(str(name))
                    button.on_click(self._named_callback(str(name)))
                    self.named_buttons[str(name)] = button
        with gui.add_folder("Drag the tool"):
            self.full_pose = gui.add_checkbox("full pose (position and orientation)", False)
            self.full_pose.on_update(lambda _: self._set_full_pose(self.full_pose.value))
            self.status = gui.add_markdown("Drag the gizmo on the tool: the arm follows.")

    def _build_layers(
        self,
        scene: Any,
        maps: list[Any],
        paths: list[Any],
        knots: Any,
        bases: list[Any],
        color_by: str | None,
        max_voxels: int,
    ) -> None:
        s, gui, k, size = self.server.scene, self.server.gui, self._scale, self.drawing.size
        self.layers: dict[str, Any] = {}
        for i, m in enumerate(maps):
            cloud = cloud_of(m, color_by=color_by, max_voxels=max_voxels)
            node = _layers.add_cloud(s, f"/maps/{i}", cloud, k, 0.004 * size)
            self.layers[f"map {i}"] = node
            with gui.add_folder(f"{type(m).__name__} {i}"):
                box = gui.add_checkbox("show", True)
                box.on_update(_show_callback(node))
                gui.add_html(_layers.legend_html(cloud, self.arm.length_unit))
        for i, p in enumerate(paths):
            self.layers[f"path {i}"] = _layers.add_path(
                s, f"/paths/{i}", p, k, 0.006 * size, _colors.PATH
            )
        if knots is not None:
            points = np.asarray(self.arm.position(np.asarray(knots, dtype=float)))
            self.layers["knots"] = _layers.add_points(s, "/knots", points, k, 0.02 * size)
        for i, b in enumerate(bases):
            self.layers[f"base {i}"] = _layers.add_ghost_base(s, f"/bases/{i}", b, k, size)
        if scene is not None:
            self.notes += _layers.add_obstacles(s, scene, k, 4 * size)

    def _place_camera(self) -> None:
        """Looks at the arm from the side of its reach (not along it), a little above."""
        frames = np.asarray(self.arm.fk_frames(self._q))[:, :3, 3] * self._scale
        center = 0.5 * (frames.min(axis=0) + frames.max(axis=0))
        reach_dir = frames[-1, :2] - frames[0, :2]
        norm = float(np.linalg.norm(reach_dir))
        u = reach_dir / norm if norm > 1e-9 * self._size else np.array([1.0, 0.0])
        side = np.array([u[1], -u[0], 0.0]) + 0.4 * np.array([u[0], u[1], 0.0])
        view = side / np.linalg.norm(side) + np.array([0.0, 0.0, 0.6])
        cam = self.server.initial_camera
        cam.look_at = center
        cam.position = center + 1.4 * self._size * view / np.linalg.norm(view)

    # --- the configuration ---

    @property
    def q(self) -> npt.NDArray[np.float64]:
        """The configuration shown, (n,) radians / length units (a copy)."""
        return self._q.copy()

    @property
    def url(self) -> str:
        """The page's address, ``http://host:port``."""
        return f"http://{self.server.get_host()}:{self.server.get_port()}"

    def set_q(self, q: npt.ArrayLike, *, move_target: bool = True) -> npt.NDArray[np.float64]:
        """Shows a configuration.

        Args:
            q: (n,) joint values inside the limits, radians / length units.
            move_target: also put the gizmo on the tool (as a slider does; a drag
                leaves it where it was dragged).

        Returns:
            ``arm.fk_frames(q)``, (n+1, 4, 4), length units.

        Raises:
            InputError: ``q`` of the wrong length, not finite or outside the limits.
        """
        q = _check_q(self.arm, q)
        with self._lock, self.server.atomic():
            self._q = q
            frames = self.drawing.update(q)
            self._sync_sliders()
            if move_target:
                self._move_target(frames[-1])
                self._mark(True)
                self.error_line.visible = False
        return frames

    def _sync_sliders(self) -> None:
        self._syncing = True
        try:
            for i, slider in enumerate(self.sliders):
                value = min(max(_to_slider(self.arm, i, self._q[i]), slider.min), slider.max)
                slider.value = value  # type: ignore[misc]  # viser's setter, typed read-only
        finally:
            self._syncing = False

    def _slider_callback(self, i: int) -> Any:
        def moved(event: Any) -> None:
            if self._syncing:
                return
            with self._lock:
                q = self._q.copy()
                q[i] = _from_slider(self.arm, i, float(event.target.value))
                self.set_q(np.clip(q, self.arm.lower, self.arm.upper))

        return moved

    def show_named(self, name: str) -> npt.NDArray[np.float64]:
        """Shows one of the arm's named configurations (an SRDF ``group_state``), as
        its button in the page does.

        Args:
            name: a key of ``arm.named_configurations``.

        Returns:
            ``arm.fk_frames(q)`` of that configuration, (n+1, 4, 4), length units.

        Raises:
            InputError: ``name`` is not one of the arm's named configurations.
        """
        named = getattr(self.arm, "named_configurations", None) or {}
        if name not in named:
            known = ", ".join(map(repr, named)) or "none"
            raise InputError(
                f"name: got {name!r}; expected one of the arm's named configurations ({known})"
            )
        return self.set_q(np.asarray(named[name], dtype=float))

    def _named_callback(self, name: str) -> Any:
        return lambda _: self.show_named(name)

    # --- dragging the tool ---

    def _set_full_pose(self, full: bool) -> None:
        self._drag = ToolDrag(self.arm, full_pose=full)

    def _move_target(self, pose: npt.NDArray[np.float64]) -> None:
        self.target.position = pose[:3, 3] * self._scale
        self.target.wxyz = quat_from_matrix(pose[:3, :3])

    def _mark(self, reached: bool, text: str | None = None) -> None:
        self.target_marker.color = _colors.REACHED if reached else _colors.UNREACHED
        self.status.content = text or "Drag the gizmo on the tool: the arm follows."

    def _on_target_event(self, event: Any) -> None:
        t = event.target
        pose = np.eye(4)
        pose[:3, :3] = matrix_from_quat(t.wxyz)
        pose[:3, 3] = np.asarray(t.position, dtype=float) / self._scale
        self._submit(pose)

    def _submit(self, pose: npt.NDArray[np.float64]) -> None:
        """Solves the newest target; moves arriving while a solve runs are merged
        into the next one (only the latest counts), so the arm never lags behind."""
        self._pending = pose
        if not self._solving.acquire(blocking=False):
            return
        try:
            while self._pending is not None:
                target, self._pending = self._pending, None
                self._apply_drag(target)
        finally:
            self._solving.release()

    def drag_to(self, pose: npt.ArrayLike) -> DragResult:
        """Moves the gizmo to ``pose`` and solves as a drag there does.

        Args:
            pose: (4, 4) tool target in the world frame, length units; or a (3,)
                position (the current orientation kept).

        Returns:
            The drag's result: ``q``, ``reached``, ``position_error`` (length
            units), ``orientation_error`` (rad, full-pose drags), ``reason``.

        Raises:
            InputError: ``pose`` not a finite (4, 4) pose or (3,) position.
        """
        p = np.asarray(pose, dtype=float)
        if p.shape == (3,):
            full = np.asarray(self.arm.fk(self._q), dtype=float)
            full[:3, 3] = p
            p = full
        if p.shape != (4, 4) or not np.isfinite(p).all():
            raise InputError(f"pose: expected a finite (4, 4) pose or (3,) position, got {p.shape}")
        with self._lock:
            self._move_target(p)
            return self._apply_drag(p)

    def _apply_drag(self, target: npt.NDArray[np.float64]) -> DragResult:
        with self._lock:
            res = self._drag.solve(self._q, target)
            self.set_q(res.q, move_target=False)
            self.last_drag = res
            self._mark(res.reached, None if res.reached else _unreached_text(self.arm, res))
            if not res.reached:
                tool = np.asarray(self.arm.fk(res.q))[:3, 3]
                seg = np.stack([tool, target[:3, 3]])[None] * self._scale
                self.error_line.points = seg.astype(np.float32)
            self.error_line.visible = not res.reached
            return res

    # --- output ---

    def html(self) -> str:
        """The scene as one self-contained HTML page (no server, no network): the
        arm at the current configuration (with its meshes: waits for them to load)
        and every layer; no GUI."""
        self.meshes_loaded.wait()
        return str(self.server.scene.as_html())

    def save(self, path: str | os.PathLike[str]) -> str:
        """Writes :meth:`html` to a file.

        Args:
            path: the file to write (``.html``).

        Returns:
            The path written.

        Raises:
            OSError: the file cannot be written.
        """
        path = os.fspath(path)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(self.html())
        return path

    def _repr_html_(self) -> str:
        return (
            f'<iframe src="{self.url}" width="100%" height="520" '
            'style="border:none" title="arm5dof viewer"></iframe>'
        )

    def show(self) -> None:
        """Shows the live viewer inline in Jupyter (an iframe of :attr:`url`); outside
        Jupyter, opens it in the web browser."""
        try:
            from IPython.core.getipython import get_ipython  # type: ignore[import-not-found]
            from IPython.display import HTML, display  # type: ignore[import-not-found]
        except ImportError:
            get_ipython = None  # noqa: N806
        if get_ipython is not None and get_ipython() is not None:
            display(HTML(self._repr_html_()))
            return
        import webbrowser

        webbrowser.open(self.url)

    def wait(self) -> None:
        """Blocks until Ctrl-C (``KeyboardInterrupt``) or :meth:`close`."""
        while not self._closed:
            time.sleep(0.2)

    def close(self) -> None:
        """Stops the server (and the trajectory playback)."""
        with self._lock:  # the mesh loader checks it under the lock before drawing
            if self._closed:
                return
            self._closed = True
        if self.playback is not None:
            self.playback.stop()
        with contextlib.redirect_stdout(io.StringIO()):  # viser's "Server stopped"
            self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if getattr(self, "_closed", False) else self.url
        return f"<arm5dof Viewer of {self.arm.name or 'an arm'} ({self.arm.dof} joints) at {state}>"


def _server(host: str, port: int) -> viser.ViserServer:
    """A quiet viser server: its address banner is dropped (:attr:`Viewer.url` and
    the command line say where it is), and the page has no share button (which would
    open a public tunnel to this machine)."""
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host=host, port=port, verbose=False)
    server.gui.configure_theme(show_share_button=False)
    return server


def _grid_cell(size: float) -> float:
    """A round grid cell (a power of ten, metres) of about a tenth of ``size``."""
    return float(10.0 ** math.floor(math.log10(max(size, 1e-9) / 5.0)))


def _show_callback(node: Any) -> Any:
    def toggled(event: Any) -> None:
        node.visible = bool(event.target.value)

    return toggled


def _as_list(x: Any) -> list[Any]:
    if x is None:
        return []
    if isinstance(x, (list, tuple)):
        return list(x)
    return [x]


def _check_arm(arm: Any) -> Any:
    if not isinstance(arm, Arm):
        raise InputTypeError(f"arm: expected an arm5dof.Arm, got {type(arm).__name__}")
    return arm


def _check_q(arm: Any, q: npt.ArrayLike | None) -> npt.NDArray[np.float64]:
    if q is None:
        return np.asarray(arm.qmid, dtype=float).copy()
    arm.fk(q)  # the core's checks of shape and finiteness, with its messages
    qq = np.asarray(q, dtype=float).copy()
    if qq.shape != (arm.dof,):
        raise InputError(
            f"q: expected one configuration of {arm.dof} joint values, got shape {qq.shape}"
        )
    outside = [i for i in range(arm.dof) if not arm.lower[i] <= qq[i] <= arm.upper[i]]
    if outside:
        i = outside[0]
        raise InputError(
            f"q[{i}]: expected a value within the joint limits [{arm.lower[i]:g}, "
            f"{arm.upper[i]:g}], got {qq[i]:g}"
        )
    return qq


def _check_port(port: int | None) -> int:
    if port is None:
        return DEFAULT_PORT
    if isinstance(port, bool) or not isinstance(port, (int, np.integer)):
        raise InputTypeError(f"port: expected an integer, got {type(port).__name__}")
    if not 0 <= int(port) <= 65535:
        raise InputError(f"port: expected 0 (any free port) to 65535, got {port}")
    return int(port)


def _slider_range(arm: Any, i: int) -> tuple[float, float]:
    """The slider's ends in its unit; an infinite limit is shown as one turn or
    the arm's reach from the middle."""
    lo, hi = float(arm.lower[i]), float(arm.upper[i])
    if not math.isfinite(lo) or not math.isfinite(hi):
        span = math.pi if arm.kinds[i] == "R" else reach(arm)
        lo = lo if math.isfinite(lo) else (hi if math.isfinite(hi) else 0.0) - 2 * span
        hi = hi if math.isfinite(hi) else lo + 2 * span
    return _to_slider(arm, i, lo), _to_slider(arm, i, hi)


def _round_step(span: float) -> float:
    """A power of ten giving 1,000 to 10,000 slider positions over ``span``."""
    return float(10.0 ** math.floor(math.log10(span / 1000.0))) if span > 0 else 1.0


def _to_slider(arm: Any, i: int, value: float) -> float:
    return math.degrees(value) if arm.kinds[i] == "R" else float(value)


def _from_slider(arm: Any, i: int, value: float) -> float:
    return math.radians(value) if arm.kinds[i] == "R" else float(value)


def _unreached_text(arm: Any, res: DragResult) -> str:
    text = f"**Out of reach**: {res.position_error:.3g} {arm.length_unit} from the target"
    if res.orientation_error is not None:
        text += f", {math.degrees(res.orientation_error):.3g} deg"
    return text + f" ({res.reason})."


class _MeshesLoaded(threading.Event):
    """Set once the link meshes are read and drawn. They are read after the first
    page has drawn its first frame, or when this event is waited for (by
    :meth:`Viewer.html` and :meth:`Viewer.save` too), whichever comes first."""

    def __init__(self, start: Any) -> None:
        super().__init__()
        self._start = start

    def wait(self, timeout: float | None = None) -> bool:
        self._start()
        return super().wait(timeout)
