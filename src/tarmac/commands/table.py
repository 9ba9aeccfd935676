"""``tarmac table``: coefficient table for the remap core from a calibration file.

The float source maps come from ``cv2.initUndistortRectifyMap``: by default the output
keeps the input's size and camera matrix (as ``cv2.undistort``); ``--new-camera optimal``
uses ``cv2.getOptimalNewCameraMatrix`` with ``--alpha``; ``--rectify`` uses the file's
rectification R and projection P (stereo). They are encoded into 32-bit words
(``docs/cores/remap.md``) and written as ``.npy`` (uint32 H×W) and optionally as a
``.hex`` file (one 8-digit word per line, raster order, for ``$readmemh``).
"""

from __future__ import annotations


from tarmac.calib.tables import NEW_CAMERA_CHOICES
from tarmac.commands import add_command


def add_table_options(p, rectify_option=True):
    if rectify_option:
        p.add_argument("--rectify", action="store_true", help="use the file's rectification R and projection P")
    p.add_argument("--new-camera", choices=NEW_CAMERA_CHOICES, default="same",
                   help="output camera matrix: same = the input's (default), optimal = getOptimalNewCameraMatrix")
    p.add_argument("--alpha", type=float, default=0.0, help="alpha for --new-camera optimal (0 … 1, default 0)")
    p.add_argument("--n-lines", type=int, default=256, help="N_LINES of the core (sets its reach; default 256)")
    p.add_argument("--allow-reach-fill", action="store_true",
                   help="write pixels beyond the core's reach as fill instead of failing")


def register(sub):
    p = add_command(sub, "table", "make a remap coefficient table (.npy, .hex) from a calibration file", __doc__)
    p.add_argument("--calib", required=True, metavar="CAM.yaml", help="calibration file (OpenCV YAML)")
    add_table_options(p)
    p.add_argument("-o", "--output", required=True, metavar="TABLE.npy", help="table as .npy (uint32 H×W)")
    p.add_argument("--hex", metavar="TABLE.hex", help="also write the words as hex text for $readmemh")
    p.set_defaults(func=run)


def describe(stats) -> str:
    dy = "none in frame" if stats["dy_min"] is None else f"{stats['dy_min']} … {stats['dy_max']}"
    return (f"fill {stats['filled']} px ({100 * stats['fill_fraction']:.2f} %), dy {dy} "
            f"(reach −{stats['reach_up']} … +{stats['reach_down']}), beyond reach {stats['beyond_reach']} px")


def run(args) -> int:
    from tarmac.calib.camfile import load_calibration
    from tarmac.calib.tables import save_table, undistort_table, write_hex

    cal = load_calibration(args.calib)
    table, stats = undistort_table(cal, rectify=args.rectify, new_camera=args.new_camera, alpha=args.alpha,
                                   n_lines=args.n_lines, allow_reach_fill=args.allow_reach_fill)
    save_table(args.output, table)
    print(f"table {table.shape[1]}x{table.shape[0]}: {describe(stats)}")
    print(f"wrote {args.output}")
    if args.hex:
        write_hex(args.hex, table)
        print(f"wrote {args.hex}")
    return 0


def add_remap_io_options(p, compare_help: str) -> None:
    """The options undistort and rectify share around the remap core: backend, fill, --compare."""
    from tarmac.stages import BACKENDS

    p.add_argument("--backend", choices=BACKENDS, default="model",
                   help="model = golden model on the CPU (default); rtl = the Verilator-simulated core")
    p.add_argument("--fill", type=int, default=0, help="value of pixels with no source (0 … 255, default 0)")
    p.add_argument("--compare", metavar="PNG", help=compare_help)


def checked_fill(fill: int) -> int:
    """``--fill`` as the core takes it (one byte), else a TarmacError before anything is read."""
    from tarmac.errors import TarmacError

    if not 0 <= fill <= 255:
        raise TarmacError(f"--fill must be 0 … 255 (got {fill})")
    return fill
