"""Are Unser's cluster shade and prominence worth adding to the texture core?

    .venv/bin/python bench/texture_cluster.py [--scenes out/belt_texture] [--out bench/results/texture_cluster.md]

The sequences of ``bench/belt_texture.py`` (run it first; it renders them). Samples as
``tarmac train-ground --weight cells`` draws them (pixels the belt's grid reads, as often as
cells read them; 4000 a camera frame): training from the 16 training sequences, test from
every 9th frame of the four seed-0 runs. The same AdaBoost (32 stumps, SAMME, classes
balanced) on the core's 8 features and on those plus the two cluster attributes
(``tarmac.eval.texture.cluster_features``, exact integers); per-pixel (cell-weighted)
balanced accuracy, recall and false-alarm rate on the test samples.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from machine import machine_lines, write_result

import numpy as np

from tarmac.eval import texture as tx
from tarmac.models import texture as tm


def gather(dirs, per_frame: int, rng, stride: int = 1):
    from tarmac.scene.sequence import load_sequence

    X, Y = [], []
    for d in dirs:
        seq = load_sequence(d)
        cnt = tx.cell_counts(seq)
        for c in tx.colour_cameras(seq):
            for i in range(0, len(seq), stride):
                rgb, lab = tx.frame_labels(seq, i, c)
                f, full = tm.centred_features(rgb)
                f = np.concatenate([f, tx.cluster_features(rgb)], -1).reshape(-1, 10)
                ok = full.ravel() & (cnt[c].ravel() > 0)
                for cls in (0, 1):
                    idx = np.flatnonzero((lab.ravel() == cls) & ok)
                    if len(idx):
                        p = cnt[c].ravel()[idx].astype(np.float64)
                        idx = rng.choice(idx, min(len(idx), per_frame // 2), p=p / p.sum())
                    X.append(f[idx])
                    Y.append(np.full(len(idx), cls, np.int8))
    return np.concatenate(X), np.concatenate(Y)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default="out/belt_texture")
    ap.add_argument("--out", default="bench/results/texture_cluster.md")
    a = ap.parse_args()
    root = Path(a.scenes)
    train = sorted(root.glob("tr_*"))
    test = sorted(root.glob("eval_*"))
    if len(train) != 16 or len(test) != 4:
        print(f"{root}: run bench/belt_texture.py first (16 tr_* and 4 eval_* sequences)", file=sys.stderr)
        return 1
    rng = np.random.default_rng(0)
    xtr, ytr = gather(train, 4000, rng)
    xte, yte = gather(test, 4000, rng, 9)
    rows = []
    names = tm.FEATURES + ("shade", "prom")
    for label, k in (("8 (the core's)", 8), ("10 (+ shade, prominence)", 10)):
        t0 = time.perf_counter()
        clf = tx.fit(tx.Samples(xtr[:, :k], ytr), 32, 0)
        p = clf.predict(xte[:, :k].astype(np.float64))
        t = time.perf_counter() - t0
        tp = int(((p == 1) & (yte == 1)).sum())
        fp = int(((p == 1) & (yte == 0)).sum())
        rec = tp / max(int((yte == 1).sum()), 1)
        fpr = fp / max(int((yte == 0).sum()), 1)
        used = np.bincount([e.tree_.feature[0] for e in clf.estimators_ if e.tree_.node_count > 1], minlength=10)
        use = ", ".join(f"{names[i]} ×{n}" for i, n in enumerate(used) if n)
        rows.append(f"| {label} | {0.5 * (rec + 1 - fpr):.4f} | {rec:.3f} | {fpr:.4f} | {use} | {t:.0f} s |")
    text = "\n".join([
        "# Texture classifier: cluster shade and prominence (in the core as its CLUSTER = 1 build since 2026-12-24) — do they help?",
        "",
        "Command: `.venv/bin/python bench/texture_cluster.py` (after `bench/belt_texture.py`, whose sequences it reads).",
        "",
        f"Samples as `tarmac train-ground --weight cells` draws them: training {len(ytr)} ({int((ytr == 1).sum())} obstacle) "
        f"from the 16 belt training sequences, test {len(yte)} ({int((yte == 1).sum())} obstacle) from every 9th frame of "
        "the four seed-0 runs (clear, night, fog, rain). AdaBoost, 32 stumps, classes balanced, decision at score 0 (no bias).",
        "",
        "| features | balanced accuracy (test) | recall | false alarms on ground | stumps per feature | fit + predict |",
        "|---|---|---|---|---|---|",
        *rows,
        "",
        *machine_lines("scikit-learn and NumPy, one thread"),
        "",
    ])
    write_result(text, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
