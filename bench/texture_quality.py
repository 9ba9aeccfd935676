"""Per-pixel quality of the ground / obstacle classifier on scenes not used for training.

    .venv/bin/python bench/texture_quality.py [--scenes out/scenes] [--out bench/results/texture_quality.md]
                                              [--model-out src/tarmac/models/texture_default.json]

Renders (when absent) small sequences of the four weathers with ``tarmac scene --scale 0.5``:
training seeds 11-14 and test seeds 21-24 (other airports: obstacles, textures and route
positions all differ), two frames each. Trains one model on every training sequence
(``tarmac train-ground``'s code, 32 stumps), then on each test frame counts obstacle
pixels found (TP), ground pixels called obstacle (FP) and obstacle pixels missed (FN), sky
and the 4-pixel window border left out, for the integer model (= the RTL) and for the float
reference (the same attributes from OpenCV float Lab and box filters, scikit-learn's
``predict`` of the same fitted ensemble).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from machine import machine_lines, write_result

import numpy as np

from tarmac.eval import texture as tx
from tarmac.models import texture as tm

WEATHERS = ("clear", "night", "fog", "rain")
TRAIN = [(11, 5), (12, 20), (13, 35), (14, 3)]
TEST = [(21, 12), (22, 28), (23, 5), (24, 16)]


def render(root: Path, kind: str, weather: str, seed: int, start: float) -> Path:
    d = root / f"{kind}_{weather}_{seed}"
    if not (d / "meta.yaml").exists():
        subprocess.run([str(Path(sys.executable).with_name("tarmac")), "scene", "--preset", weather, "--frames", "2",
                        "--seed", str(seed), "--start", str(start), "--scale", "0.5", "--no-progress", "--force",
                        str(d)], check=True, stdout=subprocess.DEVNULL)
    return d


IPM_TEXT = ("Sequences `ipm_<weather>_0` (seed 0, not a training airport; 30 frames from 3 s in: the tug, a "
            "person and cones ahead, as `bench/ipm_detection.py`): `tarmac ipm` mono with its defaults (frame n "
            "against n − 4, true motion, threshold 16, erode 3, dilate 5, blobs ≥ 12 px) on frames 4, 9, … 29; the "
            "texture mask of the same frame (the default stumps) resampled into IPM's ground grid (4–30 m ahead, "
            "±8 m, 0.1 m/px; nearest); per grid pixel inside IPM's valid area.")
IPM_NOTE = ("A grid pixel is an obstacle in the truth when the visible pixel it samples sees an obstacle (the "
            "obstacle's image stretched over the ground behind it, as IPM sees it), in the current view or, for "
            "IPM's own yardstick, in the current or the earlier view (`tarmac.ipm.truth.GridTruth.region`).")


def ipm_compare(root: Path, model) -> list[str]:
    """Texture vs the IPM detector (``tarmac ipm`` mono, its defaults) on the same frames, in
    the IPM's ground grid: the texture mask resampled into the grid (nearest), both against
    the grid truth (grid pixels whose visible pixel sees an obstacle: the current frame's,
    and IPM's own yardstick, the current or the earlier view's), inside the IPM's valid area."""
    import cv2

    from tarmac.ipm.pipeline import Ipm, IpmSettings
    from tarmac.ipm.truth import GridTruth
    from tarmac.scene.sequence import load_sequence

    out = ["| weather | frames | truth | texture precision | recall | IPM precision | recall |",
           "|---|---|---|---|---|---|---|"]
    for w in WEATHERS:
        d = root / f"ipm_{w}_0"
        if not (d / "meta.yaml").exists():
            subprocess.run([str(Path(sys.executable).with_name("tarmac")), "scene", "--preset", w, "--frames", "30",
                            "--seed", "0", "--start", "3", "--scale", "0.5", "--no-progress", "--force", str(d)],
                           check=True, stdout=subprocess.DEVNULL)
        seq = load_sequence(d)
        ipm = Ipm(seq, IpmSettings())
        gt = GridTruth(ipm)
        mx, my = ipm.maps["vis"]
        c = {k: np.zeros((2, 2, 3), np.int64) for k in ("cur", "region")}
        fr = list(ipm.frames())[::5]
        for i in fr:
            det = ipm.detect(i)
            rgb = np.ascontiguousarray(seq.vis(i)[..., ::-1])
            tex = cv2.remap(tm.classify(rgb, model), mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT) > 0
            for name, truth in (("cur", gt.ids("vis", i) > 0), ("region", gt.region(i) > 0)):
                lab = np.where(det.valid, truth.astype(np.int8), -1)
                c[name][0, 0] += tx.pr(tex, lab)
                c[name][1, 0] += tx.pr(det.mask > 0, lab)
        for name, label in (("cur", "current view"), ("region", "current ∪ earlier view")):
            pt, rt, _ = prf(*c[name][0, 0])
            pi, ri, _ = prf(*c[name][1, 0])
            out.append(f"| {w} | {len(fr)} | {label} | {pt:.3f} | {rt:.3f} | {pi:.3f} | {ri:.3f} |")
    return out


def pictures(root: Path, model) -> None:
    """Per weather, frame 0 of test seed 23: the frame, then obstacles found (red), missed
    (blue) and ground called obstacle (yellow) over the grey frame; truth outlines in green."""
    import cv2

    out = Path(__file__).resolve().parents[1] / "docs" / "cores" / "img"
    for w in WEATHERS:
        d = render(root, "test", w, 23, 5)
        _, _, rgb, lab = next(iter(tx.iter_frames([d])))
        m = tm.classify(rgb, model).astype(bool)
        g = np.repeat(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)[..., None], 3, 2) // 2
        g[m & (lab == 1)] = (255, 40, 40)
        g[~m & (lab == 1)] = (40, 80, 255)
        g[m & (lab == 0)] = (230, 200, 0)
        edge = cv2.morphologyEx((lab == 1).astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
        g[edge] = (0, 255, 0)
        cv2.imwrite(str(out / f"texture_{w}.png"), np.concatenate([rgb, g], 1)[..., ::-1])
        print(f"wrote {out / f'texture_{w}.png'}")


def prf(tp, fp, fn):
    p = tp / (tp + fp) if tp + fp else float("nan")
    r = tp / (tp + fn) if tp + fn else float("nan")
    f = 2 * p * r / (p + r) if tp else 0.0
    return p, r, f


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", default="out/scenes")
    ap.add_argument("--out")
    ap.add_argument("--model-out", help="also save the trained model here")
    ap.add_argument("--no-ipm", action="store_true", help="skip the comparison with the IPM detector")
    ap.add_argument("--pictures", metavar="MODEL", help="only write docs/cores/img/texture_<weather>.png: "
                    "a test frame per weather classified with this model, and exit")
    ap.add_argument("--ipm-only", metavar="MODEL", help="only the IPM comparison, with this model file "
                    "(writes --out, e.g. bench/results/texture_vs_ipm.md)")
    args = ap.parse_args()
    root = Path(args.scenes)
    if args.pictures:
        pictures(root, tm.load_model(args.pictures))
        return
    if args.ipm_only:
        lines = ["# Ground / obstacle classifier against the IPM detector, same frames", "",
                 f"Command: `.venv/bin/python bench/texture_quality.py --ipm-only {args.ipm_only}` (from the "
                 "repository root). " + IPM_TEXT, ""]
        lines += ipm_compare(root, tm.load_model(args.ipm_only)) + ["", IPM_NOTE, ""]
        write_result("\n".join(lines + machine_lines("the model is single-threaded NumPy") + [""]), args.out)
        return
    train = [render(root, "train", w, s, t) for w in WEATHERS for s, t in TRAIN]
    test = {w: [render(root, "test", w, s, t) for s, t in TEST] for w in WEATHERS}
    t0 = time.perf_counter()
    smp = tx.collect(train, 20000, 0)
    clf = tx.fit(smp, tm.MAX_STUMPS, 0)
    model = tx.to_model(clf, {"sequences": [d.name for d in train], "samples": int(len(smp.y)),
                              "obstacle_samples": int((smp.y == 1).sum()), "seed": 0})
    acc = float(((tm.score(smp.x, model) > 0) == (smp.y == 1)).mean())
    model.meta["train_accuracy"] = round(acc, 4)
    model.meta["summary"] = f"{len(model.feature)} stumps, {len(train)} sequences (bench/texture_quality.py), train acc {acc:.3f}"
    t_train = time.perf_counter() - t0
    if args.model_out:
        model.save(args.model_out)
    rows, agree = [], []
    tot = {"int": np.zeros(3, np.int64), "float": np.zeros(3, np.int64)}
    for w in WEATHERS:
        c = {"int": np.zeros(3, np.int64), "float": np.zeros(3, np.int64)}
        nobs = 0
        for _, _, rgb, lab in tx.iter_frames(test[w]):
            lab = lab.copy()
            lab[:3] = -1
            lab[-4:] = -1
            lab[:, :4] = -1
            lab[:, -4:] = -1
            mi = tm.classify(rgb, model)
            mf = tx.float_classify(rgb, clf)
            agree.append(float((mi == mf).mean()))
            c["int"] += tx.pr(mi, lab)
            c["float"] += tx.pr(mf, lab)
            nobs += int((lab == 1).sum())
        for k in c:
            tot[k] += c[k]
        rows.append((w, nobs, *prf(*c["int"]), *prf(*c["float"])))
    rows.append(("all", int(tot["int"][0] + tot["int"][2]), *prf(*tot["int"]), *prf(*tot["float"])))
    used = ", ".join(f"{tm.FEATURES[k]} ×{int(n)}" for k, n in zip(*np.unique(model.feature, return_counts=True)))
    lines = ["# Ground / obstacle classifier: per-pixel quality on unseen scenes", "",
             "Command: `.venv/bin/python bench/texture_quality.py` (from the repository root; renders the "
             "scenes into `out/scenes` when absent).", "",
             f"Training: {len(train)} sequences (seeds 11–14, the four weathers, 2 frames each, visible camera "
             f"480×360), {len(smp.y)} balanced samples ({int((smp.y == 1).sum())} obstacle), 32 AdaBoost rounds "
             f"in {t_train:.0f} s; stumps kept {len(model.feature)} ({used}); accuracy on the training samples "
             f"{acc:.3f}.", "",
             "Test: seeds 21–24 (other airports), 2 frames each, per weather; pixels of obstacles (truth "
             "`_obstacle.png`) and of the ground (`_ground.png`); sky and the window border left out.", "",
             "| weather | obstacle px | precision (int = RTL) | recall | F1 | precision (float + sklearn) | recall | F1 |",
             "|---|---|---|---|---|---|---|---|"]
    for w, n, p, r, f, pf, rf, ff in rows:
        lines.append(f"| {w} | {n} | {p:.3f} | {r:.3f} | {f:.3f} | {pf:.3f} | {rf:.3f} | {ff:.3f} |")
    lines += ["", f"Integer model and float reference agree on {100 * np.mean(agree):.2f} % of the pixels "
              f"(mean over {len(agree)} test frames).", "",
              "These are the car rig's front-camera stumps (the core's built-in ones). On the camera belt they "
              "fail (grid IoU 0.04); the belt's stumps, trained for the grid (`tarmac train-ground --weight cells "
              "--bias auto`), and their grid IoU per weather: `bench/belt_texture.py` → `texture_belt.md`; "
              "cluster shade / prominence, measured as extra features: `bench/texture_cluster.py` → "
              "`texture_cluster.md`.", ""]
    if not args.no_ipm:
        lines += ["## Against the IPM detector, same frames", "", IPM_TEXT, ""]
        lines += ipm_compare(root, model) + ["", IPM_NOTE, ""]
    lines += machine_lines("the model is single-threaded NumPy") + [""]
    write_result("\n".join(lines), args.out)


if __name__ == "__main__":
    main()
