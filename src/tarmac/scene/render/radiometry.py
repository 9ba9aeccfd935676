"""LWIR radiometry: Planck band radiance, temperature and detector counts."""

from __future__ import annotations


import numpy as np


def planck_band_radiance(T, lam0_um: float = 8.0, lam1_um: float = 14.0, n: int = 121) -> np.ndarray:
    """Band radiance [W m^-2 sr^-1] of a black body at temperature ``T`` [K] (Planck's law)."""
    h, c, k = 6.62607015e-34, 2.99792458e8, 1.380649e-23
    lam = np.linspace(lam0_um, lam1_um, n) * 1e-6
    T = np.asarray(T, dtype=np.float64)
    spec = 2 * h * c**2 / lam**5 / np.expm1(h * c / (lam * k * T[..., None]))
    return np.trapezoid(spec, lam, axis=-1)


_T_TABLE = np.linspace(180.0, 420.0, 961)
_L_TABLE = planck_band_radiance(_T_TABLE)


_SLOPES = (_L_TABLE[1:] - _L_TABLE[:-1]) / (_T_TABLE[1:] - _T_TABLE[:-1])
_INV_STEP = float((len(_T_TABLE) - 1) / (_T_TABLE[-1] - _T_TABLE[0]))


def band_radiance(T) -> np.ndarray:
    """Fast table lookup of :func:`planck_band_radiance` (linear interpolation, 0.25 K steps).

    ``np.interp``'s numbers exactly; arrays of more than a few thousand values go through the
    Numba kernel ``kernels.interp_table`` (NumPy's algorithm, the interval found from the
    uniform step instead of a binary search: 5-10x faster on a frame)."""
    T = np.asarray(T, dtype=np.float64)
    if T.size < 4096:
        return np.interp(T, _T_TABLE, _L_TABLE)
    from tarmac.scene.render.kernels import interp_table

    out = np.empty(T.shape)
    interp_table(np.ascontiguousarray(T), _T_TABLE, _L_TABLE, _SLOPES, _INV_STEP, out)
    return out


def radiance_to_temperature(L) -> np.ndarray:
    return np.interp(np.asarray(L, dtype=np.float64), _L_TABLE, _T_TABLE)


#: Detector response: counts = IR_OFFSET + IR_GAIN * L, IR_COUNTS_PER_K around 300 K, 300 K -> 8000.
IR_COUNTS_PER_K = 30.0
_dLdT = (band_radiance(300.5) - band_radiance(299.5))
IR_GAIN = float(IR_COUNTS_PER_K / _dLdT)
IR_OFFSET = float(8000.0 - IR_GAIN * band_radiance(300.0))
IR_MAX_COUNT = 16383


def temperature_to_counts(T) -> np.ndarray:
    """Ideal (noise-free, uniform) counts of a black body filling a pixel."""
    return IR_OFFSET + IR_GAIN * band_radiance(T)
