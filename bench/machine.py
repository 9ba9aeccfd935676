"""What machine a benchmark ran on: the line every result file starts its description with."""

from __future__ import annotations

import platform
from pathlib import Path


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (or what ``platform`` knows)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_line() -> str:
    """One line for a result file: date, CPU, cores, and the library versions that matter."""
    import os
    import time

    import cv2
    import numpy as np

    return (f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {cpu_model()}, "
            f"{os.cpu_count()} logical cores (shared with other jobs: compare within one run), "
            f"Python {platform.python_version()}, NumPy {np.__version__}, OpenCV {cv2.__version__}.")
