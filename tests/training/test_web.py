"""The web page (training/web.py): the page logic on a tiny checkpoint, and the page itself
in a real headless browser (Debian's Chromium driven by Playwright), which uploads a photo
and its depth and waits for the drawn detections and the predictions JSON."""

from __future__ import annotations

import io
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from fixtures.shapes import write_shapes_dataset
from pipeline_helpers import make_trainer, one_step_checkpoint, single_thread  # noqa: F401

from dataset_contract import DatasetError
from training.inference import GraspPointDetector
from training.web import CUSTOM_CAMERA, NO_CAMERA, analyse, camera_choices, parse_intrinsics, read_depth_bytes

REPO = Path(__file__).resolve().parents[2]
CHROMIUM = next((p for p in (os.environ.get("CHROMIUM"), shutil.which("chromium"), shutil.which("chromium-browser"))
                 if p), None)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A one-step RGB-D checkpoint and a 96 x 96 photo with its depth (.npy)."""
    tmp = tmp_path_factory.mktemp("web")
    checkpoint = one_step_checkpoint(tmp)
    photo = write_shapes_dataset(tmp / "photo", count=1, size=96, seed=5)
    return {"checkpoint": checkpoint, "photo": photo / "rgb" / "00000.png",
            "depth": photo / "depth" / "00000.npy"}


@pytest.mark.usefixtures("single_thread")
def test_analyse_draws_detections_and_writes_the_predictions_json(tiny):
    detector = GraspPointDetector.from_checkpoint(tiny["checkpoint"], localizer="voting", threshold=0.0)
    photo, depth = tiny["photo"].read_bytes(), tiny["depth"].read_bytes()
    result = analyse(detector, photo, "photo.png", depth, "photo.npy", parse_intrinsics("close_square"))
    assert result.overlay_png.startswith(b"\x89PNG") and result.overlay_data_url.startswith("data:image/png;base64,")
    entry = json.loads(result.predictions_text)["images"]["photo.png"]
    assert entry["image_size"] == [96, 96] and len(entry["points"]) == len(result.rows) > 0
    assert len(entry["point_m"]) == len(entry["points"]) and len(entry["table_normal"]) == 3
    assert {"score", "x", "y", "angle_deg", "point_m", "approach", "from"} <= set(result.rows[0])
    # a 16-bit PNG depth in mm reads like the .npy
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.load(tiny["depth"]).astype(np.uint16)).save(buffer, format="PNG")
    assert np.array_equal(read_depth_bytes(buffer.getvalue(), "d.png"), np.load(tiny["depth"]))
    # a camera without depth gives 2-D results and says so; an RGB-D model needs the depth
    with pytest.raises(DatasetError, match="RGB-D"):
        analyse(detector, photo, "photo.png", intrinsics="close_square")
    with pytest.raises(DatasetError, match="depth is 10x10"):
        analyse(detector, photo, "photo.png", Image_bytes_npy(np.zeros((10, 10))), "d.npy")
    assert parse_intrinsics(NO_CAMERA) is None
    assert parse_intrinsics(CUSTOM_CAMERA, "500, 500 47.5 47.5") == {"fx": 500.0, "fy": 500.0, "cx": 47.5, "cy": 47.5}
    with pytest.raises(ValueError, match="four numbers"):
        parse_intrinsics(CUSTOM_CAMERA, "500")
    assert {"realsense", "kinect_v2", "zed2"} <= set(camera_choices()) and "default" not in camera_choices()


@pytest.mark.usefixtures("single_thread")
def test_the_shipped_pair_runs_rgbd_with_a_depth_and_rgb_without(tiny):
    """``checkpoint=pretrained`` serves both shipped detectors; each upload picks by the depth."""
    rgbd = GraspPointDetector.from_checkpoint(tiny["checkpoint"], localizer="voting", threshold=0.0)
    photo, depth = tiny["photo"].read_bytes(), tiny["depth"].read_bytes()
    result = analyse({"rgb": rgbd, "rgbd": rgbd}, photo, "photo.png", depth, "photo.npy")
    assert json.loads(result.predictions_text)["meta"]["checkpoint"] == "pretrained:rgbd"
    assert "pretrained:rgbd" in result.message
    # without a depth the RGB one runs (here the RGB-D stand-in, which then asks for the depth)
    with pytest.raises(DatasetError, match="RGB-D"):
        analyse({"rgb": rgbd, "rgbd": rgbd}, photo, "photo.png")


def Image_bytes_npy(array: np.ndarray) -> bytes:  # noqa: N802
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server(tiny, tmp_path):
    pytest.importorskip("nicegui", reason="the web extra is not installed (pip install -e '.[web]')")
    port = free_port()
    log = (tmp_path / "server.log").open("w")  # noqa: SIM115 (open while the server runs)
    # a server, not a test: NiceGUI switches to its own test mode when it sees pytest's variable
    env = {**{k: v for k, v in os.environ.items() if not k.startswith("PYTEST")}, "HF_HUB_OFFLINE": "1",
           "OMP_NUM_THREADS": "1"}
    process = subprocess.Popen([sys.executable, "-m", "training.web", f"checkpoint={tiny['checkpoint']}",
                                f"port={port}", "localizer_kind=voting", "threshold=0.0", "intrinsics=close_square"],
                               cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        if process.poll() is not None:
            pytest.fail(f"the web server exited: {(tmp_path / 'server.log').read_text()}")
        try:
            with urllib.request.urlopen(url, timeout=2) as response:
                if response.status == 200:
                    break
        except OSError:
            time.sleep(0.5)
    else:
        process.terminate()
        pytest.fail("the web server did not answer within 90 s")
    yield url
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
    log.close()


@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium (Debian: apt-get install chromium; "
                                              "scripts/install_system_deps.sh --browser)")
def test_page_in_a_headless_browser(server, tiny, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (the web extra)")
    shots = Path(os.environ.get("TOWELGRASP_SCREENSHOTS", tmp_path))
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900}, accept_downloads=True)
            page.goto(server)
            page.wait_for_selector("[data-testid=photo] input[type=file]", state="attached", timeout=30_000)
            page.locator("[data-testid=depth] input[type=file]").set_input_files(str(tiny["depth"]))
            page.locator("[data-testid=photo] input[type=file]").set_input_files(str(tiny["photo"]))
            page.wait_for_function("() => (document.querySelector('[data-testid=json]') || {innerText: ''})"
                                   ".innerText.includes('table_normal')", timeout=60_000)
            page.wait_for_selector("[data-testid=result] img[src^='data:image/png']", timeout=10_000)
            assert "detection" in page.locator("[data-testid=status]").inner_text()
            with page.expect_download() as download:
                page.locator("[data-testid=download]").click()
            data = json.loads(Path(download.value.path()).read_text())
            page.screenshot(path=str(shots / "web_page.png"), full_page=True)
        finally:
            browser.close()
    assert data["format"] == "towelgrasp-predictions/1"
    entry = data["images"]["00000.png"]
    assert entry["image_size"] == [96, 96] and len(entry["point_m"]) == len(entry["points"]) > 0
    assert (shots / "web_page.png").stat().st_size > 10_000
