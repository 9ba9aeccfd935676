"""Bird's-eye view of a camera through the remap core: lens correction and ground homography in
one coefficient table (thesis §2.9.2, §5.5.1; the table form of Fig. 5.16).

The remap core's output frame has its input frame's size, and each output row reads source rows
within the cache's reach. :func:`birdseye_table` therefore places the bird's-eye image inside a
frame of at least the source's size, ``offset`` rows down (``cache_row_offset``), so that its
rows reach their sources; :func:`render_birdseye` runs the table and crops the view out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tarmac.errors import TarmacError
from tarmac.geometry.homography import BirdsEye, cache_row_offset, homography_maps


@dataclass(frozen=True)
class BirdsEyeTable:
    """A remap table that draws a bird's-eye view: ``table`` (frame-sized coefficient words),
    the ``frame`` (W, H) the core runs, the view's place in it (``offset`` rows down, size
    ``view.size``), and encode statistics."""

    table: np.ndarray
    frame: tuple[int, int]
    offset: int
    view: BirdsEye
    stats: dict


def birdseye_table(view: BirdsEye, camera_matrix, dist_coeffs, T_vehicle_camera, src_size,
                   n_lines: int = 256) -> BirdsEyeTable:
    """Table for the remap core: raw (distorted) camera image in, bird's-eye view out.

    Raises :class:`TarmacError` when the view's source rows spread over more rows than the cache
    holds (choose a coarser resolution, a shorter range, or more lines).
    """
    from tarmac.models.remap import encode_maps

    ws, hs = (int(a) for a in src_size)
    H = view.homography(camera_matrix, T_vehicle_camera)
    H2, (fw, fh), offset, fits = cache_row_offset(H, view.size, (ws, hs), n_lines)
    if not fits:
        raise TarmacError(f"bird's eye: the view's source rows spread beyond a {n_lines}-line cache "
                          f"({view.width}x{view.height} px at {view.resolution} m/px); use a coarser "
                          "resolution, a shorter range or more lines")
    fw, fh = max(fw, ws), max(fh, hs)
    if fw > 2047:
        raise TarmacError(f"bird's eye: frame {fw} px wide exceeds the core's 2047 columns")
    mx, my = homography_maps(H2, (fw, fh), camera_matrix=camera_matrix, dist_coeffs=dist_coeffs)
    # only the view's pixels are wanted; the rest of the frame is fill (and needs no reach)
    keep = np.zeros((fh, fw), bool)
    keep[offset:offset + view.height, :view.width] = True
    mx = np.where(keep, mx, -1.0).astype(np.float32)
    my = np.where(keep, my, -1.0).astype(np.float32)
    # the source sits in the frame's top-left corner: its coordinates stand as they are
    table, stats = encode_maps(mx, my, n_lines=n_lines, fill_beyond_reach=True)
    if stats["beyond_reach"]:
        raise TarmacError(f"bird's eye: {stats['beyond_reach']} pixels beyond the {n_lines}-line cache")
    return BirdsEyeTable(table, (fw, fh), offset, view, stats)


def render_birdseye(img: np.ndarray, bt: BirdsEyeTable, *, backend: str = "model", n_lines: int = 256,
                    fill: int = 0) -> np.ndarray:
    """The bird's-eye view of ``img`` (uint8 mono or RGB, the camera's raw image)."""
    from tarmac import stages

    fw, fh = bt.frame
    h, w = img.shape[:2]
    if (w, h) != (min(w, fw), min(h, fh)) or w > fw or h > fh:
        raise TarmacError(f"bird's eye: image {w}x{h} does not fit the table's frame {fw}x{fh}")
    frame = np.zeros((fh, fw) + img.shape[2:], np.uint8)
    frame[:h, :w] = img
    out, _ = stages.run("remap", {"frame": frame, "table": bt.table}, {"n_lines": n_lines, "fill": fill},
                        backend=backend)
    v = bt.view
    return np.ascontiguousarray(out[bt.offset:bt.offset + v.height, :v.width])
