"""Aircraft types and the envelope ahead of them (the thesis's closing idea, §6).

In a bird's-eye view the pilot sees whether an obstacle lies where the wings or the main
gear will pass. The envelope is a corridor straight ahead of the vehicle origin: the full
wingspan wide (the wing tips) and, inside it, the main-gear wheel track.

Figures (manufacturers' airport-planning documents, general dimensions):

* A320: span 35.80 m (with sharklets), main-gear track 7.59 m — Airbus, *A320 Aircraft
  Characteristics, Airport and Maintenance Planning*, §2-1-1 "General Aircraft Dimensions".
* B737-800: span 35.79 m (with winglets; 117 ft 5 in), main-gear track 5.72 m (18 ft 9 in) —
  Boeing, *737 Airplane Characteristics for Airport Planning* (D6-58325-6), §2.1.
* ATR72-600: span 27.05 m, main-gear track 4.10 m — ATR, *ATR 72 Airport Planning Manual*,
  §2-1 "General dimensions".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tarmac.errors import TarmacError

#: name -> (wingspan m, main-gear wheel track m); sources in the module docstring.
AIRCRAFT = {
    "A320": (35.80, 7.59),
    "B737-800": (35.79, 5.72),
    "ATR72": (27.05, 4.10),
}

#: Status of an obstacle (and of the frame) relative to the envelope, worst last.
CLEAR, WING, GEAR = 0, 1, 2
ZONE_NAMES = {CLEAR: "clear", WING: "wing", GEAR: "gear"}


@dataclass(frozen=True)
class Envelope:
    """The corridor ahead: ``|y| <= span/2`` (wing) and ``|y| <= track/2`` (gear), for
    ``x_min <= x <= x_min + lookahead`` metres in the vehicle frame.

    ``max_height``: points higher than this are ignored (they pass over the wing; the
    wings of these types sit below ~5 m, so a bound of 6 m keeps every ground obstacle).
    """

    aircraft: str
    span: float
    track: float
    lookahead: float = 40.0
    x_min: float = 0.0
    max_height: float = 6.0

    def zone_of_points(self, pts: np.ndarray) -> int:
        """Worst zone any of the vehicle-frame points (N×3 or N×2) falls in."""
        pts = np.asarray(pts, dtype=np.float64)
        if pts.size == 0:
            return CLEAR
        x, y = pts[:, 0], np.abs(pts[:, 1])
        ahead = (x >= self.x_min) & (x <= self.x_min + self.lookahead)
        if pts.shape[1] > 2:
            ahead &= pts[:, 2] <= self.max_height
        if np.any(ahead & (y <= self.track / 2)):
            return GEAR
        if np.any(ahead & (y <= self.span / 2)):
            return WING
        return CLEAR


def envelope_for(aircraft: str, lookahead: float = 40.0) -> Envelope:
    """The envelope of a type in :data:`AIRCRAFT` (TarmacError for another name)."""
    key = aircraft.upper()
    if key not in AIRCRAFT:
        raise TarmacError(f"unknown aircraft type {aircraft!r} (choose from {', '.join(AIRCRAFT)})")
    if not lookahead > 0:
        raise TarmacError(f"the envelope's lookahead must be positive (got {lookahead})")
    span, track = AIRCRAFT[key]
    return Envelope(key, span, track, float(lookahead))
