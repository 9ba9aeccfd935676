"""Readers of single sequence files (PNG/TIFF/NPY headers, CSV tables, extrinsics) with
errors that name the file and what is wrong with it."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.images import decode_image
from tarmac.scene.sequence.format import FRAME_RE, PNG_IEND, PNG_SIG, TRUTH_FILES


def rel(root: Path, p: Path) -> str:
    try:
        return str(p.relative_to(root))
    except ValueError:
        return str(p)


def png_header(path: Path) -> tuple[int, int, int, int]:
    """``(width, height, bit_depth, colour_type)`` from a PNG's IHDR; checks that the file ends
    with the IEND chunk (a truncated file does not).  Raises TarmacError."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            head = f.read(33)
            if size >= 45:
                f.seek(size - 12)
                tail = f.read(12)
            else:
                tail = b""
    except OSError as exc:
        raise TarmacError(f"{path}: cannot be read ({exc.strerror})") from None
    if head[:8] != PNG_SIG or head[12:16] != b"IHDR":
        raise TarmacError(f"{path}: not a PNG file ({size} bytes, bad signature)")
    if tail != PNG_IEND:
        raise TarmacError(f"{path}: truncated PNG ({size} bytes, no IEND chunk at the end)")
    w = int.from_bytes(head[16:20], "big")
    h = int.from_bytes(head[20:24], "big")
    return w, h, head[24], head[25]


_PNG_KINDS = {
    # what: (allowed (bit depth, colour type) pairs, description)
    "ir": ({(16, 0)}, "16-bit single-channel"),
    "vis": ({(8, 0), (8, 2)}, "8-bit grey or colour"),
    "vis_right": ({(8, 0), (8, 2)}, "8-bit grey or colour"),
    **{c: ({(8, 0), (8, 2)}, "8-bit grey or colour") for c in ("belt_front", "belt_rear", "belt_left", "belt_right")},
    "mask": ({(8, 0)}, "8-bit single-channel"),
    "object": ({(16, 0)}, "16-bit single-channel"),
}


def check_png(path: Path, kind: str, size: tuple[int, int], root: Path, decode: bool):
    w, h, depth, ctype = png_header(path)
    allowed, desc = _PNG_KINDS[kind]
    if (depth, ctype) not in allowed:
        raise TarmacError(f"{rel(root, path)}: expected a {desc} PNG, found bit depth {depth}, "
                          f"colour type {ctype}")
    if (w, h) != tuple(size):
        raise TarmacError(f"{rel(root, path)}: image is {w}x{h}, the calibration says {size[0]}x{size[1]}")
    if decode:
        decode_png(path, root)


def decode_png(path: Path, root: Path, *, rgb: bool = False, out: np.ndarray | None = None) -> np.ndarray:
    """A sequence's PNG as ``cv2.imdecode(..., IMREAD_UNCHANGED)`` gives it: the plain files a
    sequence stores through :func:`tarmac.png.decode_png_bytes` (libdeflate + a Numba
    unfilter, 0.6x the CPU of OpenCV's decoder on a full-size frame pair, the same arrays),
    any other through OpenCV. ``rgb``: colour in RGB / RGBA order instead of BGR / BGRA;
    ``out``: filled and returned when it has the image's shape and dtype (the plain files only;
    see ``decode_png_bytes``)."""
    from tarmac.png import decode_png_bytes

    try:
        try:
            data = path.read_bytes()
        except OSError:
            data = b""  # decode_image says what is wrong with the path
        img = decode_png_bytes(data, rgb=rgb, out=out)
        if img is None:
            img = decode_image(path)
            if rgb and img.ndim == 3:
                img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB if img.shape[2] == 3 else cv2.COLOR_BGRA2RGBA)
        return img
    except TarmacError as exc:
        raise TarmacError(f"{rel(root, path)}: corrupt PNG ({exc})") from None


def _npy_header(path: Path, root: Path):
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(f)
            else:
                shape, _, dtype = np.lib.format.read_array_header_2_0(f)
            offset = f.tell()
    except (OSError, ValueError) as exc:
        raise TarmacError(f"{rel(root, path)}: not a NumPy .npy file ({exc})") from None
    expected = offset + int(np.prod(shape)) * dtype.itemsize
    if size != expected:
        raise TarmacError(f"{rel(root, path)}: truncated .npy ({size} bytes, expected {expected})")
    return shape, dtype


_TIFF_TYPES = {3: ("H", 2), 4: ("I", 4)}  # SHORT, LONG


def tiff_header(path: Path, root: Path | None = None) -> dict:
    """Tags of a TIFF's first image (width, height, bits, sample format, samples per pixel) from
    its header; checks that every strip/tile the file points to lies inside it (a truncated file
    fails).  Raises TarmacError."""
    import struct

    name = rel(root, path) if root is not None else str(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise TarmacError(f"{name}: cannot be read ({exc.strerror})") from None
    if len(data) < 8 or data[:4] not in (b"II*\x00", b"MM\x00*"):
        raise TarmacError(f"{name}: not a TIFF file ({len(data)} bytes, bad signature)")
    e = "<" if data[:2] == b"II" else ">"
    ifd = struct.unpack(e + "I", data[4:8])[0]
    if ifd + 2 > len(data):
        raise TarmacError(f"{name}: truncated TIFF (directory beyond the end of the file)")
    n = struct.unpack(e + "H", data[ifd:ifd + 2])[0]
    if ifd + 2 + 12 * n > len(data):
        raise TarmacError(f"{name}: truncated TIFF (directory beyond the end of the file)")
    tags = {}
    for k in range(n):
        tag, typ, count, value = struct.unpack(e + "HHII", data[ifd + 2 + 12 * k: ifd + 14 + 12 * k])
        if typ not in _TIFF_TYPES:
            continue
        fmt, size = _TIFF_TYPES[typ]
        if count * size <= 4:
            raw = data[ifd + 10 + 12 * k: ifd + 10 + 12 * k + count * size]
        else:
            if value + count * size > len(data):
                raise TarmacError(f"{name}: truncated TIFF (tag {tag} data beyond the end of the file)")
            raw = data[value:value + count * size]
        tags[tag] = struct.unpack(e + fmt * count, raw)
    for off_tag, len_tag in ((273, 279), (324, 325)):  # strips, tiles
        if off_tag in tags and len_tag in tags:
            end = max(o + c for o, c in zip(tags[off_tag], tags[len_tag]))
            if end > len(data):
                raise TarmacError(f"{name}: truncated TIFF ({len(data)} bytes, image data runs to {end})")
    try:
        return {"width": tags[256][0], "height": tags[257][0], "bits": tags.get(258, (1,))[0],
                "format": tags.get(339, (1,))[0], "channels": tags.get(277, (1,))[0]}
    except KeyError:
        raise TarmacError(f"{name}: TIFF without image width/height tags") from None


def check_depth(path: Path, size, root: Path, decode: bool):
    if path.suffix == ".npy":
        shape, dtype = _npy_header(path, root)
        ok = dtype == np.float32 and shape == (size[1], size[0])
        found = f"{dtype} {'x'.join(map(str, shape))}"
    else:
        t = tiff_header(path, root)
        ok = t["bits"] == 32 and t["format"] == 3 and t["channels"] == 1 and (t["width"], t["height"]) == tuple(size)
        kind = "float" if t["format"] == 3 else ("int" if t["format"] == 2 else "uint")
        found = f"{t['channels']}-channel {kind}{t['bits']} {t['height']}x{t['width']}"
    if not ok:
        raise TarmacError(f"{rel(root, path)}: depth must be single-channel float32 {size[1]}x{size[0]} "
                          f"(rows x cols), found {found}")
    if decode:
        d = read_depth(path, root)
        if not np.all(np.isfinite(d)) or np.any(d < 0):
            raise TarmacError(f"{rel(root, path)}: depth has negative or non-finite values")


def read_depth(path: Path, root: Path | None = None) -> np.ndarray:
    """Depth map (float32) from a ``.tiff`` or ``.npy`` truth file."""
    name = rel(root, path) if root is not None else str(path)
    if path.suffix == ".npy":
        try:
            d = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise TarmacError(f"{name}: corrupt .npy ({exc})") from None
    else:
        try:
            d = decode_image(path)
        except TarmacError as exc:
            raise TarmacError(f"{name}: corrupt TIFF ({exc})") from None
    if d.dtype != np.float32 or d.ndim != 2:
        raise TarmacError(f"{name}: depth must be single-channel float32 (found {d.dtype} {d.shape})")
    return d


def truth_file(tdir: Path, i: int, kind: str) -> Path | None:
    for ext in TRUTH_FILES[kind]:
        p = tdir / f"{i:06d}_{kind}{ext}"
        if p.is_file():
            return p
    return None


def _split(line: str) -> list[str]:
    line = line.strip()
    return [c.strip() for c in line.split(",")] if "," in line else line.split()


def read_table(path: Path, root: Path, required, optional=(), *, text_columns=(), header=True):
    """Read a CSV (comma or whitespace separated, ``#`` comments) with named columns.

    Returns ``dict column -> array`` (float64, or list of str for ``text_columns``).  With
    ``header=False`` (TUM) the columns are ``required`` in order and a ``#`` header is optional.
    """
    name = rel(root, path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise TarmacError(f"{name}: cannot be read ({exc})") from None
    lines = [(n + 1, ln) for n, ln in enumerate(text.splitlines()) if ln.strip()]
    if header:
        if not lines:
            raise TarmacError(f"{name}: empty file (expected a header: {','.join(required)})")
        cols = [c.lstrip("#").strip() for c in _split(lines[0][1].lstrip("#"))]
        body = [(n, ln) for n, ln in lines[1:] if not ln.lstrip().startswith("#")]
        missing = [c for c in required if c not in cols]
        if missing:
            raise TarmacError(f"{name}: column(s) {', '.join(missing)} missing from the header "
                              f"(found: {', '.join(cols)}; expected: {', '.join(required)})")
        unknown = [c for c in cols if c not in required and c not in optional]
        if unknown:
            raise TarmacError(f"{name}: unknown column(s) {', '.join(unknown)} "
                              f"(known: {', '.join(tuple(required) + tuple(optional))})")
        if len(set(cols)) != len(cols):
            raise TarmacError(f"{name}: duplicate column names in the header")
    else:
        cols = list(required)
        body = [(n, ln) for n, ln in lines if not ln.lstrip().startswith("#")]
    rows = []
    for n, ln in body:
        vals = _split(ln)
        if len(vals) != len(cols):
            raise TarmacError(f"{name} line {n}: {len(vals)} values, expected {len(cols)} "
                              f"({' '.join(cols)})")
        rows.append((n, vals))
    out = {}
    for j, c in enumerate(cols):
        if c in text_columns:
            out[c] = [v[j] for _, v in rows]
            continue
        col = np.empty(len(rows))
        for i, (n, v) in enumerate(rows):
            try:
                col[i] = float(v[j])
            except ValueError:
                raise TarmacError(f"{name} line {n}: column '{c}' is not a number ({v[j]!r})") from None
            if not np.isfinite(col[i]):
                raise TarmacError(f"{name} line {n}: column '{c}' is not finite ({v[j]!r})")
        out[c] = col
    if "t" in out and out["t"].size > 1:
        d = np.diff(out["t"])
        if np.any(d <= 0):
            i = int(np.nonzero(d <= 0)[0][0])
            raise TarmacError(f"{name} line {body[i + 1][0]}: time {out['t'][i + 1]!r} does not increase "
                              f"(previous {out['t'][i]!r})")
    out["_rows"] = len(rows)
    return out


def frame_indices(folder: Path, root: Path) -> list[int]:
    idx = []
    for p in folder.iterdir():
        if p.name.endswith(".tmp"):
            raise TarmacError(f"{rel(root, p)}: left-over temporary file (an interrupted write?)")
        m = FRAME_RE.match(p.name)
        if m:
            idx.append(int(m.group(1)))
    idx.sort()
    return idx


def check_numbering(cam: str, idx: list[int], root: Path):
    if not idx:
        raise TarmacError(f"{cam}/ holds no frames (expected {cam}/000000.png, {cam}/000001.png, ...)")
    expected = set(range(idx[-1] + 1))
    gaps = sorted(expected - set(idx))
    if gaps:
        shown = ", ".join(f"{cam}/{g:06d}.png" for g in gaps[:5]) + (" ..." if len(gaps) > 5 else "")
        raise TarmacError(f"frame numbering gap: {shown} missing ({len(gaps)} of {idx[-1] + 1}; "
                          f"frames must run from 000000 without gaps)")


def load_extrinsics(path: Path, root: Path, cameras) -> dict:
    name = rel(root, path)
    if not path.is_file():
        raise TarmacError(f"{name} is missing (camera-to-vehicle transforms T_vehicle_<camera>)")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise TarmacError(f"{name}: not OpenCV FileStorage YAML ({exc.msg.strip()})") from None
    if not fs.isOpened():
        raise TarmacError(f"{name}: could not be opened as OpenCV FileStorage")
    out = {}
    try:
        for cam in cameras:
            node = fs.getNode(f"T_vehicle_{cam}")
            if node.empty():
                raise TarmacError(f"{name}: node 'T_vehicle_{cam}' is missing")
            m = node.mat()
            if m is None or m.size != 16:
                raise TarmacError(f"{name}: node 'T_vehicle_{cam}' must be a 4x4 matrix")
            T = np.asarray(m, dtype=np.float64).reshape(4, 4)
            R = T[:3, :3]
            if (not np.all(np.isfinite(T)) or np.abs(R.T @ R - np.eye(3)).max() > 1e-6
                    or abs(np.linalg.det(R) - 1) > 1e-6 or np.abs(T[3] - [0, 0, 0, 1]).max() > 1e-9):
                raise TarmacError(f"{name}: 'T_vehicle_{cam}' is not a rigid transform "
                                  f"(rotation block not orthonormal or last row not 0 0 0 1)")
            out[cam] = T
    finally:
        fs.release()
    return out
