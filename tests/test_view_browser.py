"""The viewer in a real browser: Debian's headless Chromium driven by selenium.

What a person would check: the page loads without console errors; the arm is where
its FK says (pixels of the links' colour at the projected link midpoints, through
the camera the page reports back); typing a joint value into the page moves the arm
as FK says; dragging the tool (the viewer's drag path) moves it as IK says, and an
unreachable target turns the gizmo's marker red; the exported HTML renders with the
network off. The screenshots land in ``$ARM5DOF_SCREENSHOTS`` (``docs/figures`` when
the docs are refreshed), else in the test's temporary directory.

Skips, with the reason, without viser/selenium or without Debian's ``chromium`` and
``chromium-driver`` (``.ci/run`` installs them).
"""

from __future__ import annotations

import io
import os
import shutil
import time

import numpy as np
import pytest

import arm5dof

viser = pytest.importorskip(
    "viser", reason='the viewer extra is missing: pip install "arm5dof[viewer]"'
)
webdriver = pytest.importorskip("selenium.webdriver", reason="selenium (test extra) is missing")
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="Debian's chromium and chromium-driver are not installed (apt-get install chromium chromium-driver)",
)

WIDTH, HEIGHT = 1000, 700
#: How long the page may take to draw (software WebGL on a loaded 2-core machine).
RENDER_TIMEOUT = 60.0


@pytest.fixture(scope="module")
def browser():
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        f"--window-size={WIDTH},{HEIGHT}",
        "--force-device-scale-factor=1",
    ):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    driver.set_page_load_timeout(RENDER_TIMEOUT)
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    out = os.environ.get("ARM5DOF_SCREENSHOTS") or str(tmp_path_factory.mktemp("shots"))
    os.makedirs(out, exist_ok=True)
    return out


@pytest.fixture(scope="module")
def viewer():
    arm = arm5dof.paper_arm()
    v = arm5dof.view(arm, paths=arm5dof.spiral(60), port=0)
    yield v
    v.close()


def _console_errors(driver) -> list[str]:
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def _client(viewer, timeout: float = RENDER_TIMEOUT):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        clients = list(viewer.server.get_clients().values())
        if clients and clients[-1].camera.fov:
            return clients[-1]
        time.sleep(0.05)
    raise AssertionError("the page never connected to the viewer")


def _project(camera, points: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Pixels (u, v) of world points (metres) through the page's camera (viser's
    convention: OpenCV camera axes, +z forward, +y down; vertical fov)."""
    r = _rotation(np.asarray(camera.wxyz, dtype=float))
    p = (np.asarray(points, dtype=float) - np.asarray(camera.position)) @ r
    f = 1.0 / np.tan(camera.fov / 2.0)
    w, h = size
    x = p[:, 0] / p[:, 2] * f / (w / h)
    y = p[:, 1] / p[:, 2] * f
    return np.stack([(x + 1) / 2 * w, (y + 1) / 2 * h], axis=1)


def _rotation(wxyz: np.ndarray) -> np.ndarray:
    from arm5dof.view._geometry import matrix_from_quat

    return matrix_from_quat(wxyz)


def _screenshot(driver) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB"))


def _is_arm_colour(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the links' orange (``_colors.ARM``) under any lighting: red well
    above green, green well above blue."""
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    return (r > 90) & (r - g > 30) & (g - b > 25)


def _link_midpoints(viewer, q) -> np.ndarray:
    """Midpoints (metres) of the drawn links longer than a fifth of the longest."""
    from arm5dof.view._geometry import body_frames, skeleton_points

    arm = viewer.arm
    pts = skeleton_points(arm, body_frames(arm, np.asarray(arm.fk_frames(q)))) * viewer._scale
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = seg > 0.2 * seg.max()
    return (0.5 * (pts[:-1] + pts[1:]))[keep]


def _arm_drawn_at(driver, viewer, q, *, radius: int = 6) -> tuple[bool, np.ndarray]:
    """Waits until every long link's midpoint has arm-coloured pixels around it."""
    camera = _client(viewer).camera
    end = time.monotonic() + RENDER_TIMEOUT
    while True:
        img = _screenshot(driver)
        h, w = img.shape[:2]
        uv = np.rint(_project(camera, _link_midpoints(viewer, q), (w, h))).astype(int)
        hits = []
        for u, v in uv:
            patch = img[max(v - radius, 0) : v + radius + 1, max(u - radius, 0) : u + radius + 1]
            hits.append(bool(_is_arm_colour(patch).any()))
        print(time.monotonic() - end + RENDER_TIMEOUT, uv.tolist(), hits, camera.position)
        if all(hits) or time.monotonic() > end:
            return all(hits), img
        time.sleep(0.25)


def _save(img: np.ndarray, path: str) -> None:
    from PIL import Image

    Image.fromarray(img).save(path)


def test_page_loads_without_errors_and_shows_the_arm_where_fk_puts_it(browser, viewer, shots):
    browser.get(viewer.url)
    ok, img = _arm_drawn_at(browser, viewer, viewer.q)
    _save(img, os.path.join(shots, "viewer.png"))
    assert ok, "no arm-coloured pixels at the projected links"
    assert _console_errors(browser) == []
    # and not everywhere: most of the page is not the arm
    assert _is_arm_colour(img).mean() < 0.2
