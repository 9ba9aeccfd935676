"""tarmac_bilinear_weights and tarmac_bilinear against tarmac.models.bilinear, with stalls.

Random fractions, parities and neighbours, `en` low about a third of the clocks; every
output is checked in every clock once the pipeline holds defined words.
"""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.bilinear import bilinear, bilinear_weights
from tarmac.sim.runner import core_sources, run_sim

pytestmark = pytest.mark.rtl

N = 600


def limbs(words: list[int], n_limbs: int) -> np.ndarray:
    return np.asarray([[(w >> (32 * i)) & 0xFFFFFFFF for i in range(n_limbs)] for w in words],
                      dtype=np.int64)


def pipeline_model(en, entries, last_stage, depth):
    """Output during each cycle of a `depth`-stage pipeline loading on `en`.

    `entries[t]` enters at the edge ending cycle t; `last_stage(entry, t)` forms the value
    the last register takes at that edge (it may read inputs of cycle t). None = undefined.
    """
    stages = [None] * depth
    out = []
    for t in range(len(en)):
        out.append(stages[-1])
        if en[t]:
            last = stages[-2] if depth > 1 else entries[t]
            stages = [entries[t]] + stages[:-2] + [None if last is None else last_stage(last, t)]
    return out


def check(got, want, what):
    for t, w in enumerate(want):
        if w is not None:
            assert got[t] == w, f"{what}, cycle {t}: rtl {got[t]:#x}, model {w:#x}"


def test_weights():
    rng = np.random.default_rng(1)
    fx, fy = rng.integers(0, 64, N), rng.integers(0, 64, N)
    fx[:8], fy[:8] = [0, 63, 0, 63, 32, 1, 63, 0], [0, 63, 63, 0, 32, 62, 1, 0]
    pr, pc = rng.integers(0, 2, N), rng.integers(0, 2, N)
    en = (rng.random(N) < 0.7).astype(np.int64)
    res = run_sim("tarmac_bilinear_weights", core_sources("common/bilinear_weights"),
                  {"FRAC_W": 6}, "tarmac.sim.tb_vectors",
                  {"in_names": "en,fx,fy,par_r,par_c", "out_names": "w", "in_en": en,
                   "in_fx": fx, "in_fy": fy, "in_par_r": pr, "in_par_c": pc})
    s, t_, u, v = (np.asarray(a) for a in bilinear_weights(fx, fy))

    def packed(i):
        # bank k = {r, c} takes the neighbour at (row offset r ^ pr, column offset c ^ pc)
        role = {(0, 0): s[i], (1, 0): t_[i], (0, 1): u[i], (1, 1): v[i]}
        return sum(int(role[((k >> 1) ^ pr[i], (k & 1) ^ pc[i])]) << (13 * k) for k in range(4))

    want = pipeline_model(en, list(range(N)), lambda i, t: packed(i), 2)
    check(np.asarray(res["out_w"])[1:].tolist(), want, "weights")


@pytest.mark.parametrize("nch", [1, 3])
def test_bilinear(nch):
    rng = np.random.default_rng(10 + nch)
    fx, fy = rng.integers(0, 64, N), rng.integers(0, 64, N)
    s, t_, u, v = (np.asarray(a) for a in bilinear_weights(fx, fy))
    w = np.stack([s, u, t_, v], axis=1)  # any order: w[k] goes with d[k]
    px = rng.integers(0, 256, (N, 4, nch))
    px[:4] = 255  # largest sums: no overflow
    fill = rng.random(N) < 0.2
    fill_data = rng.integers(0, 1 << (8 * nch), N)
    en = (rng.random(N) < 0.7).astype(np.int64)
    d_words = [sum(int(px[i, k, c]) << (8 * c + 8 * nch * k) for k in range(4) for c in range(nch))
               for i in range(N)]
    w_words = [sum(int(w[i, k]) << (13 * k) for k in range(4)) for i in range(N)]
    res = run_sim("tarmac_bilinear",
                  core_sources("common/bilinear"),
                  {"NCH": nch, "CH_W": 8, "FRAC_W": 6}, "tarmac.sim.tb_vectors",
                  {"in_names": "en,d,w,s_fill,fill_data", "out_names": "p", "in_en": en,
                   "in_d": limbs(d_words, 3), "in_w": limbs(w_words, 2),
                   "in_s_fill": fill.astype(np.int64), "in_fill_data": fill_data})
    # A = d[0] with S, C = d[1] with U, B = d[2] with T, D = d[3] with V
    p = bilinear(px[:, 0], px[:, 2], px[:, 1], px[:, 3], fx[:, None], fy[:, None])
    word = [sum(int(p[i, c]) << (8 * c) for c in range(nch)) for i in range(N)]

    def last(i, t):
        return int(fill_data[t]) if fill[i] else word[i]

    want = pipeline_model(en, list(range(N)), last, 4)
    check(np.asarray(res["out_p"])[1:].tolist(), want, f"bilinear NCH={nch}")
