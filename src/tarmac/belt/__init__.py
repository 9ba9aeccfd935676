"""The camera belt (thesis §2.9.1, §4.5.2, §5.5.2): four classified images fused by one table
into an occupancy grid, moved by odometry into the robot or world frame and accumulated.

Host side: the fetcher table from calibration + extrinsics (:func:`build_table`), poses from
odometry, the rigid maps of the frame change, the per-camera detectors and the pictures;
the integer stages themselves are :mod:`tarmac.models.belt`. Documentation: ``docs/belt.md``.
"""

from tarmac.belt.table import BeltTable, build_table
from tarmac.belt.pipeline import BeltSettings, BeltRun, run_belt

__all__ = ["BeltRun", "BeltSettings", "BeltTable", "build_table", "run_belt"]
