"""Training and evaluation of the ground / obstacle classifier (``tarmac.models.texture``).

Training (``tarmac train-ground``): per-pixel samples from sequences with truth
(``truth/<cam>/NNNNNN_obstacle.png``, ``_ground.png``; docs/scene.md): the integer features
of the window centred on each labelled pixel (``centred_features``), obstacle pixels = 1,
ground pixels = 0, sky and the window border left out; a balanced random subset; scikit-learn
AdaBoost (SAMME) over depth-1 trees; each stump turned into integers: threshold
``floor(t)`` (the features are integers, so ``x <= t`` is ``x <= floor(t)``) and the weights
``+-alpha`` scaled so that the largest is 4096, rounded.

The float reference (benchmark, quality): the same attributes computed in float64 from
OpenCV's float L*a*b* and box filters (:func:`float_features`), classified by the fitted
scikit-learn ensemble.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tarmac.models import texture as tm


@dataclass
class Samples:
    x: np.ndarray      # N x 8 int64 features
    y: np.ndarray      # N, 1 = obstacle
    #: ``weight="cells"``: the sequence of each sample (N) and, per sequence, the mass of the
    #: population its samples were drawn from (G x 2: grid cells reading ground / obstacle
    #: pixels); None: pixels, balanced
    group: np.ndarray | None = None
    mass: np.ndarray | None = None


def frame_labels(seq, i: int, cam: str = "vis"):
    """RGB frame, its labels (1 obstacle, 0 ground, -1 neither) of sequence ``seq``."""
    rgb = np.ascontiguousarray(seq.image(cam, i)[..., ::-1]) if cam != "ir" else None
    t = seq.truth(i, cam)
    lab = np.full(t.ground.shape, -1, np.int8)
    lab[t.ground] = 0
    lab[t.obstacle] = 1
    return rgb, lab


def colour_cameras(seq) -> list[str]:
    """The cameras a classifier is trained on: ``vis`` when the sequence has it (the car rig),
    else every camera-belt camera (``belt_*``)."""
    if "vis" in seq.cameras:
        return ["vis"]
    return [c for c in seq.cameras if c.startswith("belt_")]


def iter_frames(seq_dirs, cam: str | None = "vis"):
    """``(dir, frame, rgb, labels)`` of every frame; ``cam`` None: every :func:`colour_cameras`."""
    from tarmac.scene.sequence import load_sequence

    for d in seq_dirs:
        seq = load_sequence(d)
        for c in ([cam] if cam is not None else colour_cameras(seq)):
            for i in range(len(seq)):
                yield d, i, *frame_labels(seq, i, c)


def cell_counts(seq) -> dict:
    """Per belt camera, an (H, W) int64 image: how many cells of the belt's default fetcher
    table (``tarmac.belt.build_table``, both sources) read each pixel; 0 = a pixel the grid
    never uses (sky, the far field, the vehicle's body)."""
    from tarmac.belt.table import build_table
    from tarmac.models.belt import ADDR_MASK, CAM_SHIFT, VALID_BIT
    from tarmac.scene.occupancy import GridSpec

    cams = tuple(c for c in seq.cameras if c.startswith("belt_"))
    t = build_table(seq.calib, seq.T_vehicle_camera, seq.occupancy_spec or GridSpec(), cams)
    w = t.words.reshape(-1).astype(np.int64)
    w = w[(w & VALID_BIT) != 0]
    out = {}
    for k, c in enumerate(cams):
        W, H = seq.calib[c].image_size
        a = w[((w >> CAM_SHIFT) & 3) == k] & ADDR_MASK
        out[c] = np.bincount(a, minlength=W * H)[:W * H].reshape(H, W)
    return out


def collect(seq_dirs, per_frame: int = 20000, seed: int = 0, weight: str = "pixels",
            cluster: bool = False, colour_norm: bool = False) -> Samples:
    """Samples, up to ``per_frame // 2`` obstacle and as many ground pixels a frame (camera).

    ``weight="pixels"``: drawn uniformly from each class (balanced). ``weight="cells"`` (belt
    sequences): only pixels the occupancy grid reads (:func:`cell_counts`), each drawn with a
    probability proportional to the number of cells that read it, so that the classifier is
    trained on the ground the grid sees, as often as the grid sees it; the classes' cell
    masses are kept (``Samples.mass``) for :func:`choose_bias`. ``colour_norm``: features of
    ``tm.normalise_colour(rgb)`` (a model trained so records ``meta["colour_norm"]``)."""
    from tarmac.scene.sequence import load_sequence

    if weight not in ("pixels", "cells"):
        raise ValueError(f"weight must be pixels or cells (got {weight!r})")
    rng = np.random.default_rng(seed)
    xs, ys, gs = [], [], []
    mass = np.zeros((len(seq_dirs), 2))
    for g, d in enumerate(seq_dirs):
        seq = load_sequence(d)
        cams = colour_cameras(seq)
        if weight == "cells":
            if not all(c.startswith("belt_") for c in cams):
                raise ValueError(f"{d}: weight cells needs a camera-belt sequence (tarmac scene --rig belt)")
            counts = cell_counts(seq)
        for c in cams:
            for i in range(len(seq)):
                rgb, lab = frame_labels(seq, i, c)
                if colour_norm:
                    rgb = tm.normalise_colour(rgb)
                f, full = tm.centred_features(rgb, cluster)
                ok = full.ravel()
                if weight == "cells":
                    ok = ok & (counts[c].ravel() > 0)
                for cls in (0, 1):
                    idx = np.flatnonzero((lab.ravel() == cls) & ok)
                    k = min(len(idx), per_frame // 2)
                    if weight == "cells" and len(idx):
                        p = counts[c].ravel()[idx].astype(np.float64)
                        mass[g, cls] += p.sum()
                        idx = rng.choice(idx, k, replace=True, p=p / p.sum())
                    elif len(idx) > k:
                        idx = rng.choice(idx, k, replace=False)
                    xs.append(f.reshape(-1, f.shape[-1])[idx])
                    ys.append(np.full(len(idx), cls, np.int8))
                    gs.append(np.full(len(idx), g, np.int32))
    if not xs:
        raise ValueError("no labelled pixels in these sequences")
    cells = weight == "cells"
    return Samples(np.concatenate(xs), np.concatenate(ys), np.concatenate(gs) if cells else None,
                   mass if cells else None)


def choose_bias(model: tm.Model, samples: Samples, step: int = 256) -> int:
    """The score threshold B (``score > B`` = obstacle) that maximises the mean over the
    training sequences of the IoU of obstacle cells, each sample weighted by the cell mass it
    stands for (``Samples.mass``): the grid's measure, not the balanced pixel accuracy AdaBoost
    optimises; the mean over sequences keeps one weather (fog: low-contrast obstacles) from
    being traded for the others. Multiples of ``step`` within the scores' range; ties: the
    smallest."""
    if samples.mass is None:
        raise ValueError("choose_bias needs samples drawn with weight='cells'")
    sc = tm.score(samples.x, model)
    y1 = samples.y == 1
    g = samples.group
    n = np.zeros((len(samples.mass), 2))
    np.add.at(n, (g, y1.astype(int)), 1)
    w = samples.mass[g, y1.astype(int)] / np.maximum(n[g, y1.astype(int)], 1)
    has = samples.mass[:, 1] > 0          # sequences without obstacle cells have no IoU
    best, best_iou = 0, -1.0
    lo, hi = int(sc.min()) // step * step - step, int(sc.max()) // step * step + step
    G = len(samples.mass)
    for b in range(lo, hi + 1, step):
        p = sc > b
        tp = np.bincount(g[p & y1], w[p & y1], G)
        fp = np.bincount(g[p & ~y1], w[p & ~y1], G)
        fn = np.bincount(g[~p & y1], w[~p & y1], G)
        den = tp + fp + fn
        iou = float(np.mean(np.where(den > 0, tp / np.maximum(den, 1e-30), 0.0)[has])) if has.any() else 0.0
        if iou > best_iou + 1e-12:
            best, best_iou = b, iou
    return best


def with_bias(model: tm.Model, b: int) -> tm.Model:
    """The same model deciding ``score > b``: -b folded into both weights of stump 0 (the
    core's rule stays ``score > 0``)."""
    le, gt = model.le.copy(), model.gt.copy()
    le[0] -= b
    gt[0] -= b
    return tm.Model(model.feature, model.threshold, le, gt, dict(model.meta, bias=int(b)))


def fit(samples: Samples, n_stumps: int = tm.MAX_STUMPS, seed: int = 0):
    """scikit-learn AdaBoost (SAMME, depth-1 trees) on balanced samples."""
    from sklearn.ensemble import AdaBoostClassifier
    from sklearn.tree import DecisionTreeClassifier

    x, y = samples.x.astype(np.float64), samples.y
    n1 = int((y == 1).sum())
    n0 = int((y == 0).sum())
    if n1 == 0 or n0 == 0:
        raise ValueError(f"training needs both classes (obstacle {n1}, ground {n0} samples)")
    w = np.where(y == 1, 0.5 / n1, 0.5 / n0)
    clf = AdaBoostClassifier(DecisionTreeClassifier(max_depth=1), n_estimators=n_stumps, random_state=seed)
    clf.fit(x, y, sample_weight=w)
    return clf


def to_model(clf, meta: dict | None = None) -> tm.Model:
    """Integer stumps of a fitted ensemble (classes 0 / 1)."""
    feats, thrs, les, gts, alphas = [], [], [], [], []
    for est, alpha in zip(clf.estimators_, clf.estimator_weights_):
        tr = est.tree_
        if tr.node_count < 3 or alpha <= 0:
            continue
        cls = est.classes_
        left = cls[int(np.argmax(tr.value[tr.children_left[0]]))]
        right = cls[int(np.argmax(tr.value[tr.children_right[0]]))]
        feats.append(int(tr.feature[0]))
        thrs.append(int(np.floor(tr.threshold[0])))
        les.append(1.0 if left == 1 else -1.0)
        gts.append(1.0 if right == 1 else -1.0)
        alphas.append(float(alpha))
    a = np.array(alphas)
    scale = 4096.0 / a.max() if len(a) else 1.0
    le = np.round(np.array(les) * a * scale).astype(np.int64)
    gt = np.round(np.array(gts) * a * scale).astype(np.int64)
    return tm.Model(feats, thrs, le, gt, dict(meta or {}))


# ---------------------------------------------------------------- float reference

def float_features(rgb: np.ndarray) -> np.ndarray:
    """The attributes of ``centred_features`` in float64 from OpenCV: float L*a*b*
    (scaled to the 8-bit layout), grey level L8 / 8 without rounding, box sums of the same
    windows; H x W x 8 (border values meaningless)."""
    import cv2

    lab = cv2.cvtColor(rgb.astype(np.float32) / 255, cv2.COLOR_RGB2Lab).astype(np.float64)
    L8 = lab[..., 0] * 2.55
    a8 = lab[..., 1] + 128
    b8 = lab[..., 2] + 128
    q = np.floor(np.clip(L8, 0, 255)) / 8
    q = np.floor(q)
    ql = np.zeros_like(q)
    ql[:, 1:] = q[:, :-1]
    s, d = q + ql, q - ql

    def box(v, shift_x=0):
        # sum over rows yc-3 ... yc+4 and columns xc-3+shift ... xc+4 (the model's window)
        k = np.ones((tm.WIN, tm.WIN))
        return cv2.filter2D(v, cv2.CV_64F, k, anchor=(3, 3), borderType=cv2.BORDER_CONSTANT)

    hom = 255 / (1 + d * d)
    S1, S2, D2, HS = box(s), box(s * s), box(d * d), box(hom)
    C2 = 64 * S2 - S1 * S1
    return np.stack([box(L8), box(a8), box(b8), S1, D2, HS, C2 + 64 * D2, C2 - 64 * D2], -1)


def float_classify(rgb: np.ndarray, clf) -> np.ndarray:
    """Float features + scikit-learn predict: H x W uint8 mask (border 0, as the model)."""
    f = float_features(rgb)
    h, w = rgb.shape[:2]
    out = np.zeros((h, w), np.uint8)
    ys, xs = slice(3, h - 4), slice(4, w - 4)
    inner = f[ys, xs].reshape(-1, tm.N_FEATURES)
    if inner.size:
        out[ys, xs] = clf.predict(inner).reshape(f[ys, xs].shape[:2]).astype(np.uint8)
    return out


def pr(mask: np.ndarray, lab: np.ndarray) -> tuple[int, int, int]:
    """(true positives, false positives, false negatives) of obstacle pixels, sky left out."""
    m = mask.astype(bool)
    tp = int((m & (lab == 1)).sum())
    fp = int((m & (lab == 0)).sum())
    fn = int((~m & (lab == 1)).sum())
    return tp, fp, fn


# ---------------------------------------------------------------- cluster shade / prominence

def cluster_features(rgb: np.ndarray) -> np.ndarray:
    """Unser's cluster shade and prominence of every centred window (H x W x 2 int64, aligned
    as :func:`tarmac.models.texture.centred_features`), in integers, exactly, from the window
    moments S_k = sum s^k (k = 1 ... 4) of the pair sums s (n = 64 pairs; 2 mu = S1 / n):

    * shade: ``n^3 sum (s - 2mu)^3 / n = n^2 S3 - 3 n S1 S2 + 2 S1^3`` (|.| < 2^33), floor-shifted
      right by 7: ``2^11 x`` the attribute, signed 27 bits;
    * prominence: ``n^4 sum (s - 2mu)^4 / n = n^3 S4 - 4 n^2 S1 S3 + 6 n S1^2 S2 - 3 S1^4``
      (0 ... < 2^44), shifted right by 18: ``2^6 x`` the attribute, 26 bits.

    The features k = 8, 9 of the model's cluster variant (the RTL's ``CLUSTER = 1`` build)."""
    return tm.centred_features(rgb, cluster=True)[0][..., tm.N_FEATURES:]
