"""The run report renders in headless Chromium (Debian's ``chromium``; ``.ci/run`` installs it)."""

import shutil
import subprocess

import cv2
import numpy as np
import pytest


def _chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("headless Chromium is not installed (Debian: apt-get install -y chromium; .ci/run does it)")


def test_report_renders_in_headless_chromium(tmp_path):
    from tarmac.sart.outputs import write_report

    exe = _chromium()
    rng = np.random.default_rng(0)
    key = {"frame 0: first frame": rng.integers(0, 255, (864, 1152, 3), dtype=np.uint8)}
    frames = [{"index": i, "time": i / 30, "flags": 0, "frames_lost_before": 0, "zone_name": "clear",
               "n_obstacles": 0, "truth_obstacle_pixels": None, "pose": (i * 0.2, 0.0, 0.0),
               "pose_truth": (i * 0.2, 0.01, 0.0), "times_ms": {"load": 1.0, "fusion": 2.0},
               "core_flags": {"fusion": {}}} for i in range(5)]
    doc = {"summary": "report screenshot test", "notes": ["a note"], "metrics": {"frames": 5},
           "stages": {"ran": [{"name": "fusion", "kind": "core", "core": "fusion", "note": "max"}], "absent": {}},
           "stage_ms_mean": {"fusion": 2.0}, "pose_source": "odometry", "frames": frames}
    page = tmp_path / "report.html"
    write_report(page, doc, key)
    shot = tmp_path / "shot.png"
    p = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", f"--screenshot={shot}",
                        "--window-size=1200,2400", page.as_uri()], capture_output=True, text=True, timeout=120)
    assert shot.is_file(), p.stderr[-2000:]
    img = cv2.imread(str(shot))
    assert img.shape[:2] == (2400, 1200)
    # the page drew something: text, the plots and the key frame (not one flat colour)
    assert img.std() > 20
    # the embedded key frame is noise: some 200-px-wide band of the page is that busy
    busy = [img[y:y + 200].std() for y in range(0, 2400, 200)]
    assert max(busy) > 50
