"""A trajectory on a time slider: drag the time, or play it at its own speed.

The configuration shown at time ``t`` is the trajectory's own ``q(t)``
(:meth:`arm5dof.Trajectory.at`), never clipped: a sample outside the joint limits
is shown as it is and named in the status line. The tool's path over the whole
trajectory is drawn once, as a line.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from arm5dof.view import _colors, _layers

#: Updates per second while playing.
PLAY_RATE = 30.0
#: Positions of the slider over the trajectory.
SLIDER_STEPS = 1000


class Playback:
    """The time slider, the play toggle and the tool path of a trajectory.

    Args:
        viewer: the :class:`~arm5dof.view._viewer.Viewer`.
        trajectory: an :class:`arm5dof.Trajectory` (anything with ``t``, ``q``, ``at``).
        gui: the viser GUI API.
    """

    def __init__(self, viewer: Any, trajectory: Any, gui: Any) -> None:
        self.viewer = viewer
        self.trajectory = trajectory
        t = np.asarray(trajectory.t, dtype=float)
        q = np.asarray(trajectory.q, dtype=float)
        if q.ndim != 2 or q.shape[1] != viewer.arm.dof or len(t) != len(q):
            raise _shape_error(viewer.arm.dof, q.shape)
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        arm, scale = viewer.arm, viewer._scale
        path = np.asarray(arm.position(q))
        _layers.add_path(viewer.server.scene, "/trajectory/tool", path, scale,
                         0.004 * viewer._size, _colors.TOOL_PATH)  # fmt: skip
        with gui.add_folder("Trajectory"):
            step = max((self.t1 - self.t0) / SLIDER_STEPS, 1e-9)
            self.slider = gui.add_slider("t (s)", min=self.t0, max=max(self.t1, self.t0 + step),
                                         step=step, initial_value=self.t0)  # fmt: skip
            self.slider.on_update(lambda e: self.show(float(e.target.value)))
            self.play = gui.add_checkbox("play", False)
            self.play.on_update(lambda e: self._toggle(bool(e.target.value)))
            self.status = gui.add_markdown(f"{trajectory!r}")

    def show(self, t: float) -> np.ndarray:
        """Shows the configuration at time ``t`` (s, clipped to the trajectory); returns it."""
        t = min(max(float(t), self.t0), self.t1)
        q = np.asarray(self.trajectory.at(t)[0], dtype=float).reshape(-1)
        arm = self.viewer.arm
        inside = (q >= arm.lower) & (q <= arm.upper)
        with self.viewer._lock:
            self.viewer._q = q
            frames = self.viewer.drawing.update(q)
            self.viewer._sync_sliders()
            self.viewer._move_target(frames[-1])
        outside = [arm.joint_names[i] for i in np.flatnonzero(~inside)]
        self.status.content = f"t = {t:.3f} s" + (
            f"; **outside the limits**: {', '.join(outside)}" if outside else ""
        )
        return q

    def _toggle(self, on: bool) -> None:
        if on and (self._thread is None or not self._thread.is_alive()):
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, daemon=True)
            self._thread.start()
        elif not on:
            self._stop.set()

    def _run(self) -> None:
        start, t_start = time.perf_counter(), float(self.slider.value)
        if t_start >= self.t1:
            t_start = self.t0
        while not self._stop.wait(1.0 / PLAY_RATE):
            t = t_start + time.perf_counter() - start
            if t > self.t1:
                self.show(self.t1)
                break
            self.slider.value = t
        self.play.value = False

    def stop(self) -> None:
        """Stops playing."""
        self._stop.set()


def _shape_error(dof: int, shape: tuple[int, ...]) -> Exception:
    from arm5dof import InputError

    return InputError(
        f"trajectory: expected joint samples q of shape (M, {dof}) with one time each, "
        f"got q of shape {shape}"
    )
