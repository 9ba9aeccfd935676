"""``tarmac train-ground SEQ_DIR... -o model.json``: train the ground / obstacle classifier.

The per-camera classifier of the camera belt (thesis §2.9.1, §5.5.2; docs/cores/texture.md):
integer L*a*b* colour and Unser sum/difference texture attributes over an 8 x 8 window, then
boosted decision stumps. Samples: the visible camera's pixels with truth in every frame of
every sequence (``truth/vis/NNNNNN_obstacle.png`` = 1, ``_ground.png`` = 0, sky left out; a
camera-belt sequence, ``tarmac scene --rig belt``: its four cameras' truth instead),
balanced, up to ``--per-frame`` a frame; scikit-learn AdaBoost (SAMME, depth-1 trees; install
the ``train`` extra: ``pip install -e '.[train]'``); the stumps rounded to the integers the
model and the RTL use. The model file is read by ``tarmac.models.texture.load_model``;
``--sv`` also writes the RTL package with this model as the core's default stumps.
``--cluster`` adds cluster shade and prominence (features 8, 9; a model using them needs the
core's ``CLUSTER = 1`` build). ``--colour-norm`` trains on frames whose colour saturation is
normalised per frame (``tarmac.models.texture.normalise_colour``, for fog; recorded in the
model's ``meta``, and ``tarmac belt`` then normalises its frames the same way before the
classifier).

For the belt's occupancy grid (``--weight cells``, the default on camera-belt sequences) the
samples are the pixels the grid reads, drawn as often as grid cells read them, and the
decision threshold is moved to the score that maximises the cell-weighted IoU of obstacles on
the training samples (``--bias auto``; folded into stump 0, the core still decides
``score > 0``): the grid needs a low false-alarm rate on the ground far more than the balanced
pixel accuracy AdaBoost optimises (docs/belt.md, *Detectors*).
"""

from __future__ import annotations

from tarmac.commands import add_command



def register(sub):
    p = add_command(sub, "train-ground", "train the ground/obstacle classifier (boosted stumps) on sequences", __doc__)
    p.add_argument("seq_dirs", metavar="SEQ_DIR", nargs="+", help="sequences with truth/vis/ (or truth/belt_*/)")
    p.add_argument("-o", "--output", required=True, metavar="model.json")
    p.add_argument("--stumps", type=int, default=32, help="boosting rounds, 1 ... 32 (default 32)")
    p.add_argument("--per-frame", type=int, default=20000, help="samples per frame, half each class (default 20000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--weight", choices=("pixels", "cells"), default=None,
                   help="pixels: balanced pixels; cells: the pixels the belt's grid reads, as often as "
                        "cells read them (default: cells for camera-belt sequences, else pixels)")
    p.add_argument("--bias", default=None, metavar="auto|N",
                   help="obstacle = score > N; auto: the N of best cell-weighted IoU on the training "
                        "samples (default: auto with --weight cells, else 0)")
    p.add_argument("--cluster", action="store_true",
                   help="also cluster shade and prominence (features 8, 9: the RTL's CLUSTER = 1 build)")
    p.add_argument("--colour-norm", action="store_true",
                   help="train on colour-normalised frames (tarmac.models.texture.normalise_colour: one "
                        "saturation gain per frame, for fog); the model records it and tarmac belt applies it")
    p.add_argument("--sv", metavar="PKG.sv", help="also write the RTL package with this model as default")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    import numpy as np

    from tarmac.errors import TarmacError
    from tarmac.eval import texture as tx
    from tarmac.models import texture as tm

    if not 1 <= args.stumps <= tm.MAX_STUMPS:
        raise TarmacError(f"--stumps must be 1 ... {tm.MAX_STUMPS} (got {args.stumps})")
    try:
        import sklearn  # noqa: F401
    except ImportError:
        raise TarmacError("train-ground needs scikit-learn: pip install -e '.[train]'") from None
    weight = args.weight
    if weight is None:
        from tarmac.scene.sequence import load_sequence

        belt = all(not any(c == "vis" for c in load_sequence(d).cameras) for d in args.seq_dirs)
        weight = "cells" if belt else "pixels"
    bias = args.bias if args.bias is not None else ("auto" if weight == "cells" else "0")
    if bias != "auto":
        try:
            bias = int(bias)
        except ValueError:
            raise TarmacError(f"--bias must be auto or an integer (got {args.bias!r})") from None
    try:
        smp = tx.collect(args.seq_dirs, args.per_frame, args.seed, weight, args.cluster, args.colour_norm)
        clf = tx.fit(smp, args.stumps, args.seed)
        names = [Path(d).name for d in args.seq_dirs]
        model = tx.to_model(clf, {"sequences": names, "samples": int(len(smp.y)),
                                  "obstacle_samples": int((smp.y == 1).sum()), "seed": args.seed,
                                  "weight": weight, "cluster": bool(args.cluster),
                                  "colour_norm": bool(args.colour_norm)})
        if bias == "auto":
            bias = tx.choose_bias(model, smp)
        if bias:
            model = tx.with_bias(model, bias)
    except ValueError as e:
        raise TarmacError(f"train-ground: {e}") from None
    acc = float(((tm.score(smp.x, model) > 0) == (smp.y == 1)).mean())
    model.meta["train_accuracy"] = round(acc, 4)
    model.meta["summary"] = f"{len(model.feature)} stumps, {len(names)} sequences, train acc {acc:.3f}"
    model.save(args.output)
    if args.sv:
        Path(args.sv).write_text(tm.sv_package(model))
    used = ", ".join(f"{tm.CLUSTER_FEATURES[k]} x{int(n)}" for k, n in zip(*np.unique(model.feature, return_counts=True)))
    print(f"{len(smp.y)} samples ({int((smp.y == 1).sum())} obstacle) from {len(names)} sequences: "
          f"{len(model.feature)} stumps ({used}), {weight}, bias {bias}, training accuracy {acc:.3f} -> {args.output}")
    return 0
