"""Accuracy of the census stereo core on the Middlebury pairs, next to OpenCV's matchers.

The metric is Middlebury's *bad-pixel rate*: the share of evaluated pixels whose disparity
is off by more than 1 px, an invalid output counted as bad. Evaluated pixels are the
non-occluded ones with known ground truth, minus the border no matcher can fill: the left
D columns (the full range cannot be searched there; OpenCV leaves them invalid too) and
10 px on the other three sides. Non-occluded means: ground truth known in the left view
and, where the set has a right-view map, consistent with it within 1 px (a pixel the right
camera cannot see has no right-view value pointing back at it).

Each pair is evaluated at the size where its largest ground-truth disparity fits in D
(``scale_for``): the table says which. Every matcher sees the same grey images.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.census import StereoConfig, stereo_model

BORDER = 10  # px ignored on the top, bottom and right sides


@dataclass(frozen=True)
class Pair:
    name: str
    folder: str
    left: str
    right: str
    gt: str
    gt_right: str | None
    gt_scale: float   # disparity_px = value / gt_scale (SOURCE.md)
    max_disp: float   # largest GT disparity at the stored size, px


PAIRS = (
    Pair("cones", "cones_2003_quarter", "im2.png", "im6.png", "disp2.png", "disp6.png", 4.0, 55.0),
    Pair("reindeer", "reindeer_2005_half", "view1.png", "view5.png", "disp1.png", "disp5.png", 2.0, 100.5),
    Pair("aloe", "aloe_2006_full", "aloeL.jpg", "aloeR.jpg", "aloeGT.png", None, 1.0, 211.0),
)


def scale_for(pair: Pair, disparities: int) -> int:
    """Smallest down-scaling factor (1, 2, 4, 8) that brings the pair's range inside D."""
    for f in (1, 2, 4, 8):
        if pair.max_disp / f <= disparities - 2:
            return f
    raise TarmacError(f"{pair.name}: no scale fits {disparities} disparities")


def _read(path: Path, flags) -> np.ndarray:
    img = cv2.imread(str(path), flags)
    if img is None:
        raise TarmacError(f"cannot read {path}")
    return img


def load_pair(root: Path, pair: Pair, factor: int = 1):
    """``(left, right, gt, evaluable)`` at 1/``factor`` size: grey uint8, float px, bool."""
    d = Path(root) / pair.folder
    left = _read(d / pair.left, cv2.IMREAD_GRAYSCALE)
    right = _read(d / pair.right, cv2.IMREAD_GRAYSCALE)
    gt = _read(d / pair.gt, cv2.IMREAD_GRAYSCALE).astype(np.float32) / pair.gt_scale
    known = gt > 0
    if pair.gt_right is not None:
        gtr = _read(d / pair.gt_right, cv2.IMREAD_GRAYSCALE).astype(np.float32) / pair.gt_scale
        h, w = gt.shape
        xs = np.arange(w)[None, :] - np.rint(gt).astype(np.int64)
        inside = (xs >= 0) & known
        back = np.zeros_like(gt)
        yy = np.broadcast_to(np.arange(h)[:, None], gt.shape)
        back[inside] = gtr[yy[inside], xs[inside]]
        known &= inside & (back > 0) & (np.abs(back - gt) <= 1.0)
    if factor > 1:
        h, w = left.shape
        h2, w2 = h // factor, w // factor
        left = cv2.resize(left[:h2 * factor, :w2 * factor], (w2, h2), interpolation=cv2.INTER_AREA)
        right = cv2.resize(right[:h2 * factor, :w2 * factor], (w2, h2), interpolation=cv2.INTER_AREA)
        # a block counts when all its pixels are known: its mean disparity is then exact enough
        g = gt[:h2 * factor, :w2 * factor].reshape(h2, factor, w2, factor)
        k = known[:h2 * factor, :w2 * factor].reshape(h2, factor, w2, factor)
        known = k.all(axis=(1, 3))
        gt = g.mean(axis=(1, 3)) / factor
    return left, right, gt, known


def eval_mask(known: np.ndarray, disparities: int) -> np.ndarray:
    m = known.copy()
    m[:, :disparities] = False
    m[:BORDER] = False
    m[-BORDER:] = False
    m[:, -BORDER:] = False
    return m


def bad_rate(d16: np.ndarray, gt: np.ndarray, mask: np.ndarray, invalid: np.ndarray) -> float:
    """Percent of ``mask`` pixels with ``|d - gt| > 1`` or invalid."""
    return rates(d16, gt, mask, invalid)[0]


def rates(d16, gt, mask, invalid) -> tuple[float, float, float]:
    """(bad %, density %, bad % among the valid ones) over ``mask``."""
    err = np.abs(d16.astype(np.float32) / 16.0 - gt)
    wrong = err > 1.0
    bad = wrong | invalid
    valid = mask & ~invalid
    return (100.0 * float(bad[mask].mean()), 100.0 * float(valid.sum() / max(mask.sum(), 1)),
            100.0 * float(wrong[valid].mean()) if valid.any() else 0.0)


def opencv_bm(left, right, disparities: int, block: int = 9) -> np.ndarray:
    bm = cv2.StereoBM_create(numDisparities=disparities, blockSize=block)
    return bm.compute(left, right)


def opencv_sgbm(left, right, disparities: int, block: int = 5) -> np.ndarray:
    sg = cv2.StereoSGBM_create(minDisparity=0, numDisparities=disparities, blockSize=block,
                               P1=8 * block * block, P2=32 * block * block, disp12MaxDiff=1,
                               uniquenessRatio=10, mode=cv2.STEREO_SGBM_MODE_SGBM)
    return sg.compute(left, right)


#: The settings we ship: what the RTL core runs and the datasheet recommends (the default
#: 9x7 window, and the SGM path with either window). Each beats cv2.StereoBM at D = 64 and
#: 128 on these pairs (docs/cores/census.md, "Accuracy"); plain 5x5 and 7x7 windows do not
#: at every D and are measured below as explored settings only.
def shipped(c: StereoConfig) -> bool:
    plain = c.uniqueness == 0 and c.lr_max < 0 and c.median and c.subpixel
    return plain and ((c.window == (9, 7) and c.aggregation == "none")
                      or (c.aggregation == "sgm" and c.paths == 1 and c.window in ((5, 5), (9, 7))))


#: Every setting of the table, by D: the shipped ones first, then the explored ones.
def table_settings(disparities: int) -> list[StereoConfig]:
    base = dict(disparities=disparities)
    return [
        StereoConfig(window=(9, 7), **base),
        StereoConfig(window=(5, 5), aggregation="sgm", paths=1, **base),
        StereoConfig(window=(9, 7), aggregation="sgm", paths=1, **base),
        StereoConfig(window=(5, 5), **base),
        StereoConfig(window=(7, 7), **base),
        StereoConfig(window=(9, 7), uniqueness=10, **base),
        StereoConfig(window=(9, 7), lr_max=1, **base),
        StereoConfig(window=(9, 7), aggregation="sgm", paths=1, lr_max=1, **base),
        StereoConfig(window=(9, 7), median=False, **base),
        StereoConfig(window=(5, 5), aggregation="box", box_radius=2, **base),
        StereoConfig(window=(5, 5), aggregation="sgm", paths=2, **base),
        StereoConfig(window=(5, 5), aggregation="sgm", paths=4, **base),
        StereoConfig(window=(5, 5), aggregation="sgm", paths=4, lr_max=1, **base),
    ]


def setting_label(c: StereoConfig) -> str:
    """The setting with its non-default checks, as the table prints it."""
    extra = []
    if c.uniqueness:
        extra.append(f"uniq {c.uniqueness} %")
    if c.lr_max >= 0:
        extra.append(f"LR {c.lr_max}")
    if not c.median:
        extra.append("no median")
    from tarmac.sim.census_rtl import rtl_supports

    where = "RTL" if rtl_supports(c) is None else "model"
    tag = "**shipped**, RTL" if shipped(c) else where
    return c.label() + (" + " + ", ".join(extra) if extra else "") + f" ({tag})"


def evaluate(root: Path, disparities_list=(64, 128), settings=None, progress=None):
    """Rows ``(D, matcher label, {pair: bad %}, mean %, ms)`` for every pair and matcher."""
    rows = []
    for D in disparities_list:
        data = {}
        for p in PAIRS:
            f = scale_for(p, D)
            data[p.name] = (f,) + load_pair(root, p, f)
        cfgs = settings(D) if settings else table_settings(D)
        matchers = [("cv2.StereoBM 9x9", lambda L, R: opencv_bm(L, R, D), "opencv"),
                    ("cv2.StereoSGBM 5x5", lambda L, R: opencv_sgbm(L, R, D), "opencv")]
        matchers += [(setting_label(c), (lambda c: lambda L, R: stereo_model(L, R, c))(c), "census")
                     for c in cfgs]
        for L, R in [(v[1], v[2]) for v in data.values()][:1]:
            for c in cfgs:
                stereo_model(L, R, c)  # compile every kernel before timing
        for label, fn, kind in matchers:
            per, dens, bov, ms = {}, [], [], 0.0
            for name, (f, L, R, gt, known) in data.items():
                t0 = time.perf_counter()
                d = fn(L, R)
                ms += (time.perf_counter() - t0) * 1e3
                invalid = d <= 0 if kind == "census" else d < 0
                b, de, bv = rates(np.maximum(d, 0), gt, eval_mask(known, D), invalid)
                per[name] = b
                dens.append(de)
                bov.append(bv)
                if progress:
                    progress()
            rows.append((D, label, per, float(np.mean(list(per.values()))), ms,
                         float(np.mean(dens)), float(np.mean(bov))))
    return rows, {name: v[0] for name, v in data.items()} if rows else {}


def format_table(rows, scales_by_d) -> str:
    names = [p.name for p in PAIRS]
    lines = ["| D | matcher | " + " | ".join(names) + " | **mean** | density % | bad of valid % | ms (3 pairs) |",
             "|---|---|" + "---|" * len(names) + "---|---|---|---|"]
    for D, label, per, mean, ms, dens, bov in rows:
        lines.append(f"| {D} | {label} | " + " | ".join(f"{per[n]:.1f}" for n in names)
                     + f" | **{mean:.1f}** | {dens:.0f} | {bov:.1f} | {ms:.0f} |")
    sc = "; ".join(f"D={D}: " + ", ".join(f"{n} 1/{f}" for n, f in s.items()) for D, s in scales_by_d.items())
    lines.append("")
    lines.append("Bad-pixel rate in percent (error > 1 px or invalid; non-occluded pixels; the left D columns "
                 f"and {BORDER} px on the other sides excluded). Density: valid outputs among the evaluated "
                 "pixels; bad of valid: error > 1 px among those. (**shipped**, RTL): a setting we ship (the RTL "
                 "runs it, the default 9x7 first); (RTL): the RTL runs it but we do not recommend it; (model): "
                 "in the golden model only. Times: one thread for the census model, "
                 f"OpenCV with its default threads, the machine shared. Sizes: {sc}.")
    return "\n".join(lines)
