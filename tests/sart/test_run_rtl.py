"""``tarmac run --backend rtl``: the same frame through the RTL cores under Verilator."""

import numpy as np
import pytest


@pytest.mark.slow
@pytest.mark.rtl
def test_rtl_backend_gives_the_model_frames(tmp_path):
    from tarmac.sart.aircraft import envelope_for
    from tarmac.sart.pipeline import Pipeline
    from tarmac.scene.generate import generate_sequence
    from tarmac.scene.sequence import load_sequence

    # a 102x77 / 96x72 rig: the RTL simulates every pixel of four cores
    root = generate_sequence(tmp_path / "s", preset="night-fog", frames=1, scale=0.1, start=16.5, progress=False)
    seq = load_sequence(root)
    env = envelope_for("A320")
    m = Pipeline(seq, env, backend="model").run_frame(0, keep_arrays=True)
    r = Pipeline(seq, env, backend="rtl").run_frame(0, keep_arrays=True)
    for k in ("ir_reg", "vis_u", "fused", "bev", "contour"):
        assert np.array_equal(m.arrays[k], r.arrays[k]), k
    assert r.core_flags["fusion"]["status"] == 0
    assert [(o["id"], o["zone"]) for o in r.obstacles] == [(o["id"], o["zone"]) for o in m.obstacles]
    assert r.zone == m.zone and r.flags == m.flags
