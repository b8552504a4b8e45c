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
pytestmark = [
    pytest.mark.skipif(
        CHROMIUM is None or CHROMEDRIVER is None,
        reason="Debian's chromium and chromium-driver are not installed "
        "(apt-get install chromium chromium-driver)",
    ),
    pytest.mark.skipif(
        os.environ.get("ARM5DOF_BROWSER_TESTS") == "0",
        reason="ARM5DOF_BROWSER_TESTS=0: .ci/run drives the browser in one of its test runs only",
    ),
]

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


def _drawn_at(driver, camera, points, colour, *, radius: int = 5) -> tuple[bool, np.ndarray]:
    """Waits until every point (metres) has pixels of ``colour`` (a test on an RGB
    array) around its projection; returns whether they all do, and the screenshot."""
    end = time.monotonic() + RENDER_TIMEOUT
    while True:
        img = _screenshot(driver)
        h, w = img.shape[:2]
        uv = np.rint(_project(camera, points, (w, h))).astype(int)
        hits = [
            bool(
                colour(
                    img[max(v - radius, 0) : v + radius + 1, max(u - radius, 0) : u + radius + 1]
                ).any()
            )
            for u, v in uv
        ]
        if all(hits) or time.monotonic() > end:
            return all(hits), img
        time.sleep(0.25)


def _arm_drawn_at(driver, viewer, q) -> tuple[bool, np.ndarray]:
    """Waits until every long link's midpoint has arm-coloured pixels around it."""
    camera = _client(viewer).camera
    return _drawn_at(driver, camera, _link_midpoints(viewer, q), _is_arm_colour)


def _is_error_red(rgb: np.ndarray) -> np.ndarray:
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    return (r > 150) & (g < 90) & (b < 90)


def _close_notifications(driver) -> None:
    """Closes viser's "software WebGL" notice (true here, noise in a picture)."""
    driver.execute_script(
        "document.querySelectorAll('.mantine-Notification-closeButton').forEach(b => b.click());"
    )


def _save(img: np.ndarray, path: str) -> None:
    from PIL import Image

    Image.fromarray(img).save(path)


def test_page_loads_without_errors_and_shows_the_arm_where_fk_puts_it(browser, viewer, shots):
    browser.get(viewer.url)
    _client(viewer)
    _close_notifications(browser)
    ok, img = _arm_drawn_at(browser, viewer, viewer.q)
    _save(img, os.path.join(shots, "viewer.png"))
    assert ok, "no arm-coloured pixels at the projected links"
    assert _console_errors(browser) == []
    # and not everywhere: most of the page is not the arm
    assert _is_arm_colour(img).mean() < 0.2


def test_typing_a_joint_value_in_the_page_moves_the_arm_as_fk_says(browser, viewer):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    _client(viewer)
    boxes = [
        e
        for e in browser.find_elements(By.CSS_SELECTOR, "input.mantine-NumberInput-input")
        if e.is_displayed()
    ]
    assert len(boxes) == viewer.arm.dof  # the joints' number boxes, in order
    q1_box = boxes[0]
    q1_box.send_keys(Keys.CONTROL, "a")
    q1_box.send_keys("52", Keys.ENTER)
    end = time.monotonic() + RENDER_TIMEOUT
    while abs(viewer.q[0] - np.radians(52)) > 1e-9 and time.monotonic() < end:
        time.sleep(0.05)
    assert viewer.q[0] == pytest.approx(np.radians(52), abs=1e-9)
    ok, _ = _arm_drawn_at(browser, viewer, viewer.q)
    assert ok, "the arm is not where FK of the typed configuration puts it"


def test_dragging_the_tool_moves_the_arm_as_ik_says_and_shows_what_is_out_of_reach(
    browser, viewer, shots
):
    arm = viewer.arm
    goal_q = arm.qmid + np.array([0.2, 40.0, -0.1, 0.1, 0.05])
    goal = arm.position(goal_q)
    res = viewer.drag_to(goal)
    assert res.reached and res.position_error <= 1e-6 * 200
    np.testing.assert_allclose(arm.position(viewer.q), goal, atol=1e-3)
    ok, img = _arm_drawn_at(browser, viewer, viewer.q)
    _save(img, os.path.join(shots, "viewer_drag.png"))
    assert ok, "the arm did not follow the dragged tool"
    far = goal + np.array([0.0, 0.0, 60.0])  # above the paper arm's flat workspace
    res = viewer.drag_to(far)
    assert not res.reached and res.position_error > 10.0
    assert np.all(arm.within_limits(viewer.q))
    assert tuple(viewer.target_marker.color) == arm5dof.view._colors.UNREACHED
    tool = arm.position(viewer.q)
    middle = 0.5 * (tool + far) * viewer._scale
    ok, img = _drawn_at(browser, _client(viewer).camera, middle[None], _is_error_red)
    _save(img, os.path.join(shots, "viewer_unreachable.png"))
    assert ok, "no red error line between the tool and the unreachable target"
    assert _console_errors(browser) == []


class _InitialCamera:
    """The camera the viewer sets for a new page, in the form the page reports one."""

    def __init__(self, viewer) -> None:
        cam = viewer.server.initial_camera
        self.position = np.asarray(cam.position, dtype=float)
        forward = np.asarray(cam.look_at, dtype=float) - self.position
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        from arm5dof.view._geometry import quat_from_matrix

        self.wxyz = quat_from_matrix(np.column_stack([right, down, forward]))
        self.fov = cam.fov


def test_the_exported_html_opens_offline_and_renders(browser, tmp_path, shots):
    """``arm5dof paper --view``'s scene (workspace points, spiral, IK knots), saved
    and opened from the file with the network off."""
    from arm5dof.view import paper_view

    with paper_view(n=40, port=0) as v:
        path = v.save(tmp_path / "paper.html")
        camera, knots = _InitialCamera(v), v.arm.position(v.playback.trajectory.q_knots)
    offline = {"offline": True, "latency": 0, "downloadThroughput": 0, "uploadThroughput": 0}
    browser.execute_cdp_cmd("Network.enable", {})
    browser.execute_cdp_cmd("Network.emulateNetworkConditions", offline)
    try:
        browser.get("file://" + os.path.abspath(path))
        _close_notifications(browser)
        ok, img = _drawn_at(browser, camera, knots[::8] * 1e-3, _is_knot_black, radius=3)
        errors = _console_errors(browser)
    finally:
        online = {**offline, "offline": False, "downloadThroughput": -1, "uploadThroughput": -1}
        browser.execute_cdp_cmd("Network.emulateNetworkConditions", online)
    _save(img, os.path.join(shots, "viewer_paper.png"))
    assert ok, "the IK knots are not where FK of the knots puts them"
    assert errors == []


def _is_knot_black(rgb: np.ndarray) -> np.ndarray:
    return rgb.astype(int).sum(axis=-1) < 120


def _erd_panda():
    import sysconfig

    erd = os.path.join(
        sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
    )
    urdf = os.path.join(erd, "panda_description", "urdf", "panda.urdf")
    if not os.path.exists(urdf):
        pytest.skip("example-robot-data (test extra) is not installed")
    srdf = os.path.join(erd, "panda_description", "srdf", "panda.srdf")
    return arm5dof.Arm.from_urdf(
        urdf, srdf=srdf, group="arm", package_dirs=[os.path.dirname(os.path.dirname(erd))]
    )


def _changed_at(
    driver, camera, points, before: np.ndarray, *, radius: int = 3
) -> tuple[bool, np.ndarray]:
    """Waits until the page differs from ``before`` (a screenshot) around the
    projection of every point (metres); returns whether it does, and the screenshot."""
    end = time.monotonic() + RENDER_TIMEOUT
    while True:
        img = _screenshot(driver)
        h, w = img.shape[:2]
        uv = np.rint(_project(camera, points, (w, h))).astype(int)
        diff = np.abs(img.astype(int) - before.astype(int)).sum(axis=-1) > 40
        hits = [diff[max(v - radius, 0) : v + radius + 1, max(u - radius, 0) : u + radius + 1].any()
                for u, v in uv]  # fmt: skip
        if all(hits) or time.monotonic() > end:
            return all(hits), img
        time.sleep(0.25)


def test_a_urdf_arm_shows_its_meshes_and_a_named_configuration_button_moves_it(browser, shots):
    """The Panda of example-robot-data with its Collada meshes: clicking the SRDF's
    "default" button in the page shows that configuration, and its links' meshes
    cover the projections of the link frames (the page changes there when the
    meshes are shown after a picture without them)."""
    from selenium.webdriver.common.by import By

    arm = _erd_panda()
    with arm5dof.view(arm, port=0) as v:
        assert v.meshes_loaded.wait(RENDER_TIMEOUT) and not any("mesh" in n for n in v.notes)
        browser.get(v.url)
        _client(v)
        _close_notifications(browser)
        # one lookup and a script click: each WebDriver command waits for a frame, and
        # a frame of 130k triangles in software WebGL is slow on a loaded machine
        button = browser.find_element(By.XPATH, "//button[normalize-space()='default']")
        browser.execute_script("arguments[0].click()", button)
        end = time.monotonic() + RENDER_TIMEOUT
        goal = arm.named_configurations["default"]
        while not np.array_equal(v.q, goal) and time.monotonic() < end:
            time.sleep(0.05)
        np.testing.assert_array_equal(v.q, goal)
        camera = _client(v).camera
        # frames 1-7 sit inside their links' meshes (the base and the flange excluded)
        points = np.asarray(arm.fk_frames(goal))[1:-1, :3, 3] * v._scale
        shown = _screenshot(browser)
        for node in v.drawing._visual_nodes:
            node.visible = False
        ok, bare = _changed_at(browser, camera, points, shown)
        assert ok, "hiding the meshes does not change the page at the link frames"
        for node in v.drawing._visual_nodes:
            node.visible = True
        ok, img = _changed_at(browser, camera, points, bare)
        _save(img, os.path.join(shots, "viewer_panda.png"))
        assert ok, "the link meshes do not cover the link frames"
        assert _console_errors(browser) == []
