"""Monocular EKF-SLAM host (RT-SLAM style, thesis §2.12, §4.7): :mod:`tarmac.slam.ekf` (state,
models), :mod:`tarmac.slam.zncc` (the active-search score model), :mod:`tarmac.slam.features`
(tile points), :mod:`tarmac.slam.run` (the loop), :mod:`tarmac.slam.evaluate` (evo ATE / RPE)."""

from __future__ import annotations


def single_thread_blas() -> bool:
    """Pin NumPy's OpenBLAS to one thread.  The filter's matrices are ~200 x 200: threads only
    add synchronisation, and on a loaded machine they made an update 100x slower (measured:
    168 ms vs 1.5 ms per update).  Returns whether the library call was found."""
    import ctypes
    import glob
    import os

    import numpy as np

    for lib in glob.glob(os.path.join(os.path.dirname(np.__path__[0]), "numpy.libs", "*openblas*")):
        try:
            dll = ctypes.CDLL(lib)
        except OSError:
            continue
        for name in ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                     "openblas_set_num_threads64_", "openblas_set_num_threads"):
            if hasattr(dll, name):
                getattr(dll, name)(1)
                return True
    return False
