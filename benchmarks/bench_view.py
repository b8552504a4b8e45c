"""The viewer's two targets: drag-to-IK update rate and time to first frame.

Run with the viewer extra (and, for the first frame, Debian's chromium and
chromium-driver with selenium)::

    python benchmarks/bench_view.py            # both
    python benchmarks/bench_view.py --no-browser

* **Drag rate**: target poses along a small circle around the tool (reachable), then
  along a line that leaves the workspace (out of reach), fed one by one through
  ``Viewer._submit``, the path the gizmo's callback takes: one warm-started bounded
  IK solve, FK of every frame and the pose updates of every scene node (queued to
  the page). Updates per second, on the paper arm and on a 7-joint URDF arm (the
  Panda of example-robot-data, or a 7-joint DH arm without that package).
  Target: >= 30 updates/s on 2 cores.
* **Time to first frame**: from calling ``arm5dof.view`` on the Panda with its
  visual meshes (headless Chromium already running, pointed at the address at
  once) to: ``view`` returning, the page's first frame (the skeleton; the page
  reports its camera), the meshes read and sent (they load in the background),
  and the meshes on a screenshot (software WebGL: indicative of nothing but a
  software renderer). Target: <= 2 s.
"""

from __future__ import annotations

import argparse
import os
import sys
import sysconfig
import time

import _docs
import numpy as np

import arm5dof

ERD = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)
PANDA = os.path.join(ERD, "panda_description", "urdf", "panda.urdf")


def seven_joint_arm() -> tuple[arm5dof.Arm, str]:
    if os.path.exists(PANDA):
        arm = arm5dof.Arm.from_urdf(
            PANDA, tip_link="panda_hand_tcp", package_dirs=[os.path.dirname(os.path.dirname(ERD))]
        )
        return arm, "Panda (URDF)"
    rows = [("R", 0, 0.333, 0, -90), ("R", 0, 0, 0, 90), ("R", 0, 0.316, 0, 90),
            ("R", 0, 0, 0.0825, -90), ("R", 0, 0.384, -0.0825, 90), ("R", 0, 0, 0, 90),
            ("R", 0, 0.107, 0.088, 0)]  # fmt: skip
    return arm5dof.Arm.from_dh(rows, degrees=True, length_unit="m"), "7-joint DH"


def drag_targets(arm: arm5dof.Arm, n: int, out_of_reach: bool) -> np.ndarray:
    """``n`` tool poses: a circle of a twentieth of the reach around the tool at the
    middle configuration, or a line from there to twice the reach."""
    from arm5dof.view._geometry import reach

    start = np.asarray(arm.fk(arm.qmid))
    poses = np.repeat(start[None], n, axis=0)
    r = reach(arm)
    t = np.linspace(0.0, 1.0, n)
    if out_of_reach:
        direction = start[:3, 3] - np.asarray(arm.base)[:3, 3]
        direction /= np.linalg.norm(direction)
        poses[:, :3, 3] += (t * 2.0 * r)[:, None] * direction
    else:
        a = 2 * np.pi * t
        poses[:, :3, 3] += 0.05 * r * np.stack([np.cos(a) - 1, np.sin(a), 0 * a], axis=1)
    return poses


def drag_rate(
    arm: arm5dof.Arm, *, full_pose: bool, out_of_reach: bool, n: int
) -> tuple[float, float]:
    """Updates per second through the gizmo's path, and the fraction reached."""
    with arm5dof.view(arm, port=0) as v:
        v.full_pose.value = full_pose
        targets = drag_targets(arm, n, out_of_reach)
        reached = 0
        t0 = time.perf_counter()
        for pose in targets:
            v._submit(pose)
            reached += bool(v.last_drag and v.last_drag.reached)
        dt = time.perf_counter() - t0
    return n / dt, reached / n


def first_frame(arm: arm5dof.Arm) -> dict[str, float]:
    """Seconds from calling ``arm5dof.view`` to each step of the page's start."""
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
    import test_view_browser as tb
    from selenium.webdriver.chrome.service import Service

    opts = tb.webdriver.ChromeOptions()
    opts.binary_location = tb.CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
              "--enable-unsafe-swiftshader", "--window-size=1000,700"):  # fmt: skip
        opts.add_argument(a)
    driver = tb.webdriver.Chrome(service=Service(tb.CHROMEDRIVER), options=opts)
    try:
        driver.get("about:blank")
        t0 = time.perf_counter()
        v = arm5dof.view(arm, port=0)
        times = {"view() returned": time.perf_counter() - t0}
        driver.get(v.url)
        camera = tb._client(v).camera
        times["page drew its first frame (reported its camera)"] = time.perf_counter() - t0
        v.meshes_loaded.wait()
        times[f"{len(v.drawing._visual_nodes)} meshes read and sent"] = time.perf_counter() - t0
        end = time.perf_counter() + 120.0
        while time.perf_counter() < end:  # most link midpoints not background
            img = tb._screenshot(driver)
            h, w = img.shape[:2]
            uv = np.rint(tb._project(camera, tb._link_midpoints(v, v.q), (w, h))).astype(int)
            u, r = np.clip(uv[:, 0], 0, w - 1), np.clip(uv[:, 1], 0, h - 1)
            if (img[r, u].astype(int).sum(axis=1) < 600).mean() >= 0.5:
                times["meshes on screen (screenshot)"] = time.perf_counter() - t0
                break
        v.close()
        return times
    finally:
        driver.quit()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, default=300, help="drag moves per case")
    p.add_argument("--no-browser", action="store_true", help="skip the time to first frame")
    p.add_argument(
        "--write-docs",
        action="store_true",
        help="also write the printout into this script's block of docs/performance.md",
    )
    args = p.parse_args()
    seven, seven_name = seven_joint_arm()
    print("drag-to-IK updates/s (fraction of moves reached):")
    for name, arm in (("paper arm", arm5dof.paper_arm()), (seven_name, seven)):
        for full_pose in (False, True):
            for out in (False, True):
                rate, frac = drag_rate(arm, full_pose=full_pose, out_of_reach=out, n=args.n)
                mode = "pose" if full_pose else "position"
                where = "out of reach" if out else "reachable"
                print(f"  {name:14s} {mode:8s} {where:12s} {rate:7.0f} /s  ({frac:.0%} reached)")
    if not args.no_browser and os.path.exists(PANDA):
        print(
            f"Panda with its {len(seven.visuals)} visual meshes, seconds after calling arm5dof.view:"
        )
        for what, dt in first_frame(seven).items():
            print(f"  {dt:6.2f}  {what}")


if __name__ == "__main__":
    with _docs.section("bench_view", "python benchmarks/bench_view.py"):
        main()
