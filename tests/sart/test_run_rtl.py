"""``tarmac run --backend rtl``: the SART top (compiled fast path) for the stages it covers, the
per-core RTL for the others; the frames equal the model backend's."""

import numpy as np
import pytest

from tarmac.sart.frontend import COVERS, decode_status, top_params
from tarmac.sart.pipeline import nuc_frames

#: a 102x77 / 96x72 rig (tarmac.scene at scale 0.1)
RIG = {"preset": "night-fog", "scale": 0.1, "start": 16.5, "progress": False}


@pytest.fixture(scope="module")
def seq1(tmp_path_factory):
    from tarmac.scene.generate import generate_sequence
    from tarmac.scene.sequence import load_sequence

    return load_sequence(generate_sequence(tmp_path_factory.mktemp("s1") / "s", frames=1, **RIG))


def test_top_parameters_and_status_decoding():
    p = top_params((102, 77), 4)
    assert (p["MAX_W"], p["MAX_H"], p["CLAHE_TILE"], p["N_LINES"]) == (102, 77, 256, 256)
    assert p["PTS_DEPTH"] >= 7 * 5 * 5 + 2 and p["BRIEF"] == 256 and p["PTS_DEPTH"] & (p["PTS_DEPTH"] - 1) == 0
    assert top_params((101, 77), 4)["MAX_W"] == 102  # the top's widths are even
    s = decode_status(1 << 6 | 1 << 8 | 1 << 12 | 1)
    assert s["remap_ir"] == {"status_err": 8, "reach_error": True}
    assert s["remap_vis"] == {"status_err": 2, "reach_error": False, "error": False}
    assert decode_status(1 << 16)["remap_vis"]["error"] is True
    assert s["fusion"] == {"status": 2} and s["clahe"] == {"status_err": 1}


def test_nuc_rule_matches_the_loop():
    rng = np.random.default_rng(1)
    scene = [rng.integers(0, 20000, (16, 16)).astype(np.uint16) for _ in range(3)]
    flat = np.full((16, 16), 7000, np.uint16)
    flat[0, 0] = 7100
    assert nuc_frames([scene[0], scene[1], flat, scene[2]]) == [False, False, True, False]
    assert nuc_frames([flat, scene[0]]) == [False, False]  # the first frame has no reference


def test_rtl_backend_stage_list(seq1):
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import Pipeline

    p = Pipeline(seq1, envelope_for("A320"), backend="rtl", threads=1)
    names = [i.name for i, _ in p.stages]
    assert names[0] == "sart_top" and not set(COVERS) & set(names)
    assert "sobel" in COVERS and "sobel" not in names  # the top's contour stream
    m = Pipeline(seq1, envelope_for("A320"), backend="model", threads=1)
    assert m.top is None and {"ir_8bit", "remap_ir", "remap_vis", "fusion", "sobel"} <= {i.name for i, _ in m.stages}


@pytest.mark.slow
@pytest.mark.rtl
def test_rtl_backend_gives_the_model_frames(seq1):
    """One frame, every stage on RTL: the top's views and the per-core RTL after it."""
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import Pipeline

    env = envelope_for("A320")
    m = Pipeline(seq1, env, backend="model").run_frame(0, keep_arrays=True)
    p = Pipeline(seq1, env, backend="rtl")
    r = p.run_frame(0, keep_arrays=True)
    for k in ("ir8", "ir_reg", "vis_u", "fused", "bev", "contour"):
        assert np.array_equal(m.arrays[k], r.arrays[k]), k
    assert r.core_flags["fusion"]["status"] == 0 and r.core_flags["sart_top"]["status_err"] & ~0x440 == 0
    assert [(o["id"], o["zone"]) for o in r.obstacles] == [(o["id"], o["zone"]) for o in m.obstacles]
    assert r.zone == m.zone and r.flags == m.flags
    assert p.stage_report()["rtl_top"]["cycles"] > 102 * 77


@pytest.mark.slow
@pytest.mark.rtl
def test_rtl_top_over_a_sequence_with_a_nuc_frame(tmp_path):
    """Five frames from reset (camera frame 2 a NUC shutter frame): the top's views equal the
    model backend's on every scene frame, so the CLAHE LUTs and the host's NUC handling carry
    over frame to frame. The stages after the top run on the model here (their per-core RTL
    is the one-frame test's)."""
    from tarmac.sart import hmi
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import Pipeline
    from tarmac.scene.generate import generate_sequence
    from tarmac.scene.sequence import load_sequence

    seq = load_sequence(generate_sequence(tmp_path / "s", frames=5, nuc_period=3, **RIG))
    env = envelope_for("A320")
    m = Pipeline(seq, env, backend="model", threads=1)
    p = Pipeline(seq, env, backend="rtl", threads=1)
    p.backend = "model"  # after the top: the model (and below, IPM's cores)
    if p.ipm is not None:
        p.ipm.backend = "model"
    p.plan(5)
    for i in range(5):
        a, b = m.run_frame(i, keep_arrays=True), p.run_frame(i, keep_arrays=True)
        assert (a.flags & hmi.FLAG_NUC) == (b.flags & hmi.FLAG_NUC), i
        if a.flags & hmi.FLAG_NUC:
            assert i == 2 and b.core_flags["sart_top"]["nuc_resent"] == 1
            continue  # the top shows the last scene frame with its own LUTs (tarmac.sart.frontend)
        for k in ("ir8", "ir_reg", "vis_u", "fused", "bev", "contour"):
            assert np.array_equal(a.arrays[k], b.arrays[k]), (i, k)
        assert a.flags == b.flags, i
    rep = p.stage_report()["rtl_top"]
    assert rep["frames"] == 5 and rep["nuc_frames_sent_as"] == {"2": 1}
    assert rep["cycles"] >= 5 * 102 * 77
