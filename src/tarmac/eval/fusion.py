"""Objective image-fusion metrics, each as defined in the paper that introduced it.

All take 8-bit (or float) single-channel images of one size: the two sources ``a`` (here the
infrared) and ``b`` (the visible luma) and the fused image ``f`` (its luma when colour).
Float64 throughout; a 256-level grey scale where histograms are involved.

=============  =====================================================================  ==========
metric         definition                                                             better
=============  =====================================================================  ==========
``en``         Shannon entropy of ``f``'s 256-bin histogram, bits (Roberts 2008)       higher
``sd``         standard deviation of ``f`` (contrast)                                 higher
``sf``         spatial frequency ``sqrt(RF² + CF²)``, RF/CF the RMS of horizontal /    higher
               vertical first differences (Eskicioglu & Fisher 1995)
``mi``         ``MI(a, f) + MI(b, f)``, 256x256 joint histograms, bits (Qu 2002)        higher
``qabf``       Xydeas-Petrović edge-preservation ``Q^{AB/F}`` (Electron. Lett. 2000):  higher
               Sobel strength and orientation preserved from each source, weighted
               by the source's edge strength; constants Γg 0.9994, κg −15, σg 0.5,
               Γα 0.9879, κα −22, σα 0.8, L = 1. An image fused into itself scores
               0.9748 (the sigmoids' value at full preservation), not 1.
``ssim``       ``(SSIM(a, f) + SSIM(b, f)) / 2``, Wang et al. 2004 SSIM with an 11x11  higher
               Gaussian window (σ 1.5), K1 0.01, K2 0.03, L 255
=============  =====================================================================  ==========
"""

from __future__ import annotations

import cv2
import numpy as np

from tarmac.errors import TarmacError

METRICS = ("en", "sd", "sf", "mi", "qabf", "ssim")


def _gray(img: np.ndarray, name: str) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim == 3 and a.shape[2] == 3:  # RGB: BT.601 luma, as the fusion core's Y'
        a = a.astype(np.float64) @ np.array([0.299, 0.587, 0.114])
    if a.ndim != 2:
        raise TarmacError(f"{name}: expected a grey or RGB image, got shape {a.shape}")
    return a.astype(np.float64)


def _same_size(*imgs) -> None:
    shapes = {i.shape for i in imgs}
    if len(shapes) != 1:
        raise TarmacError(f"fusion metrics need images of one size (got {sorted(shapes)})")


def _levels(a: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(a), 0, 255).astype(np.intp)


def entropy(f) -> float:
    """EN: Shannon entropy (bits) of the 256-level histogram."""
    h = np.bincount(_levels(_gray(f, "f")).ravel(), minlength=256).astype(np.float64)
    p = h[h > 0] / h.sum()
    return float(-(p * np.log2(p)).sum())


def std_dev(f) -> float:
    """SD: standard deviation of the grey levels."""
    return float(_gray(f, "f").std())


def spatial_frequency(f) -> float:
    """SF: sqrt(RF² + CF²) with RF, CF the RMS first differences along rows and columns."""
    g = _gray(f, "f")
    rf2 = np.mean(np.diff(g, axis=1) ** 2) if g.shape[1] > 1 else 0.0
    cf2 = np.mean(np.diff(g, axis=0) ** 2) if g.shape[0] > 1 else 0.0
    return float(np.sqrt(rf2 + cf2))


def _mutual_information(x: np.ndarray, y: np.ndarray) -> float:
    joint = np.bincount((_levels(x) * 256 + _levels(y)).ravel(), minlength=65536)
    p = joint.reshape(256, 256).astype(np.float64)
    p /= p.sum()
    px, py = p.sum(axis=1), p.sum(axis=0)
    nz = p > 0
    return float((p[nz] * np.log2(p[nz] / np.outer(px, py)[nz])).sum())


def mutual_information(a, b, f) -> float:
    """MI: MI(a, f) + MI(b, f), bits."""
    a, b, f = _gray(a, "a"), _gray(b, "b"), _gray(f, "f")
    _same_size(a, b, f)
    return _mutual_information(a, f) + _mutual_information(b, f)


def _sobel_edges(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    sx = cv2.Sobel(g, cv2.CV_64F, 1, 0, ksize=3, borderType=cv2.BORDER_REPLICATE)
    sy = cv2.Sobel(g, cv2.CV_64F, 0, 1, ksize=3, borderType=cv2.BORDER_REPLICATE)
    strength = np.hypot(sx, sy)
    # Orientation as in the paper, atan(sy / sx) in (-pi/2, pi/2]; a flat pixel gets pi/2.
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.where(sx == 0, np.pi / 2, np.arctan(sy / np.where(sx == 0, 1.0, sx)))
    return strength, alpha


_QG, _KG, _SG = 0.9994, -15.0, 0.5
_QA, _KA, _SA = 0.9879, -22.0, 0.8


def _edge_preservation(ga, aa, gf, af) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(ga > gf, gf / ga, np.where(ga == gf, 1.0, ga / gf))
    g = np.nan_to_num(g, nan=1.0)
    a = 1.0 - np.abs(aa - af) / (np.pi / 2)
    qg = _QG / (1.0 + np.exp(_KG * (g - _SG)))
    qa = _QA / (1.0 + np.exp(_KA * (a - _SA)))
    return qg * qa


def qabf(a, b, f) -> float:
    """Q^{AB/F} (Xydeas & Petrović 2000), L = 1."""
    a, b, f = _gray(a, "a"), _gray(b, "b"), _gray(f, "f")
    _same_size(a, b, f)
    ga, aa = _sobel_edges(a)
    gb, ab = _sobel_edges(b)
    gf, af = _sobel_edges(f)
    qaf = _edge_preservation(ga, aa, gf, af)
    qbf = _edge_preservation(gb, ab, gf, af)
    den = (ga + gb).sum()
    if den == 0:
        return 0.0  # no edge anywhere: nothing to preserve
    return float((qaf * ga + qbf * gb).sum() / den)


def _ssim(x: np.ndarray, y: np.ndarray) -> float:
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2

    def blur(z):
        return cv2.GaussianBlur(z, (11, 11), 1.5, borderType=cv2.BORDER_REFLECT)

    mx, my = blur(x), blur(y)
    vx, vy = blur(x * x) - mx * mx, blur(y * y) - my * my
    cxy = blur(x * y) - mx * my
    s = ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))
    return float(s.mean())


def ssim_score(a, b, f) -> float:
    """(SSIM(a, f) + SSIM(b, f)) / 2."""
    a, b, f = _gray(a, "a"), _gray(b, "b"), _gray(f, "f")
    _same_size(a, b, f)
    return 0.5 * (_ssim(a, f) + _ssim(b, f))


def all_metrics(a, b, f) -> dict[str, float]:
    """Every metric of :data:`METRICS` for one fused image."""
    return {"en": entropy(f), "sd": std_dev(f), "sf": spatial_frequency(f),
            "mi": mutual_information(a, b, f), "qabf": qabf(a, b, f), "ssim": ssim_score(a, b, f)}


# --------------------------------------------------------------------------- references


def average_fusion(a, b) -> np.ndarray:
    """Baseline: the mean of the two sources (float)."""
    return 0.5 * (_gray(a, "a") + _gray(b, "b"))


def max_fusion(a, b) -> np.ndarray:
    """Baseline: the per-pixel maximum of the two sources."""
    return np.maximum(_gray(a, "a"), _gray(b, "b"))


def pyramid_fusion(a, b, levels: int = 4) -> np.ndarray:
    """The classic multi-scale reference (Burt & Kolczynski 1993, simplest rule): Laplacian
    pyramids of both sources, the larger-magnitude coefficient per pixel at every detail
    level, the mean at the coarsest; float64, clipped to 0..255 after collapsing."""
    a, b = _gray(a, "a"), _gray(b, "b")
    _same_size(a, b)
    levels = max(0, min(levels, int(np.log2(max(1, min(a.shape)))) - 2))

    def laplacian(g):
        gauss = [g]
        for _ in range(levels):
            gauss.append(cv2.pyrDown(gauss[-1]))
        lap = [gauss[i] - cv2.pyrUp(gauss[i + 1], dstsize=gauss[i].shape[::-1])
               for i in range(levels)]
        return lap + [gauss[-1]]

    la, lb = laplacian(a), laplacian(b)
    fused = [np.where(np.abs(x) >= np.abs(y), x, y) for x, y in zip(la[:-1], lb[:-1])]
    f = 0.5 * (la[-1] + lb[-1])
    for detail in reversed(fused):
        f = cv2.pyrUp(f, dstsize=detail.shape[::-1]) + detail
    return np.clip(f, 0, 255)


def pair_folder(folder) -> list[tuple[str, "object", "object"]]:
    """``(name, ir path, vis path)`` of a folder with ``ir/`` and ``vis/`` files of one name
    (extensions may differ), sorted by name."""
    from pathlib import Path  # noqa: PLC0415

    root = Path(folder)
    ir_dir, vis_dir = root / "ir", root / "vis"
    for d in (ir_dir, vis_dir):
        if not d.is_dir():
            raise TarmacError(f"{root} has no {d.name}/ folder (expected ir/ and vis/ with pairs)")
    vis = {p.stem: p for p in vis_dir.iterdir() if p.is_file()}
    pairs = [(p.stem, p, vis[p.stem]) for p in sorted(ir_dir.iterdir()) if p.is_file() and p.stem in vis]
    if not pairs:
        raise TarmacError(f"{root}: no file name appears in both ir/ and vis/")
    return pairs


#: Rows of the comparison table: every Tarmac mode at its default settings, then the
#: references (float, grey).
TABLE_METHODS = ("ycbcr", "hsv", "inlay", "max", "average", "pixel max", "pyramid")


def fuse_with(method: str, ir: np.ndarray, vis_rgb: np.ndarray) -> np.ndarray:
    """The fused image of one table row: a Tarmac mode through the bit-exact model (RGB),
    or a reference (grey float). The inlay mode gets the pair's own IR statistics, as a frame
    shown twice would."""
    from tarmac.models import fusion as fm  # noqa: PLC0415

    if method in fm.MODES:
        return fm.fuse_frame(ir, vis_rgb, fm.FusionSettings(mode=method), fm.ir_stats(ir))
    y = fm.luma(vis_rgb)
    refs = {"average": average_fusion, "pixel max": max_fusion, "pyramid": pyramid_fusion}
    if method not in refs:
        raise TarmacError(f"unknown fusion method {method!r} (known: {', '.join(TABLE_METHODS)})")
    return refs[method](ir, y)


def evaluate_pairs(pairs, methods=TABLE_METHODS, progress: bool = False) -> dict[str, dict[str, float]]:
    """Mean of every metric over ``pairs`` (``(name, ir uint8, vis RGB uint8)``) per method.

    The sources the metrics compare with are the IR and the visible luma of the model.
    """
    from tqdm import tqdm  # noqa: PLC0415

    from tarmac.models.fusion import luma  # noqa: PLC0415

    sums: dict[str, dict[str, float]] = {m: dict.fromkeys(METRICS, 0.0) for m in methods}
    n = 0
    for _name, ir, vis in tqdm(pairs, desc="pairs", unit="pair", disable=not progress, leave=False):
        y = luma(vis)
        for m in methods:
            for k, v in all_metrics(ir, y, fuse_with(m, ir, vis)).items():
                sums[m][k] += v
        n += 1
    if n == 0:
        raise TarmacError("no image pairs to evaluate")
    return {m: {k: v / n for k, v in s.items()} for m, s in sums.items()}


def markdown_table(results: dict[str, dict[str, float]], title: str = "") -> str:
    """The table of :func:`evaluate_pairs` as Markdown, the best value per column in bold."""
    best = {k: max(r[k] for r in results.values()) for k in METRICS}
    head = "| method | " + " | ".join(k.upper() if k != "qabf" else "Qabf" for k in METRICS) + " |"
    lines = ([f"**{title}**", ""] if title else []) + [head, "|---|" + "---:|" * len(METRICS)]
    for m, r in results.items():
        cells = [f"**{r[k]:.3f}**" if r[k] == best[k] else f"{r[k]:.3f}" for k in METRICS]
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
