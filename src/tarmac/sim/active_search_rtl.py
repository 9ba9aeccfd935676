"""The active-search RTL on the declarative testbench: the RTL backend of the model.

:func:`active_search_tb` scripts frames and request sets (one set per frame, sent before its
frame; the first frame waits ``first_blank`` clocks so that its set is loaded first) and the
expected result packets; :func:`search_rtl` runs it and returns the parsed results per frame,
the same objects as :func:`tarmac.models.active_search.search_frame` (the SLAM host's
``--backend rtl`` can call it in place of the model).
"""

from __future__ import annotations

import numpy as np

from tarmac.models import active_search as am
from tarmac.sim.video_tb import In, Out, VideoTB


def active_search_tb(config, frames, sets, *, first_blank=4000, blank=0, watch=()):
    """A VideoTB with the frames, their request sets and the model's result packets as
    expectations; returns ``(tb, want)`` with ``want`` the n x 3 (data, tuser, tlast) beats
    of each frame's results."""
    tb = VideoTB("active_search", config,
                 inputs=[In("s_axis"), In("s_req", bits=32, video=False)],
                 outputs=[Out("m_axis", bits=32)], status=["status_err"], clear="err_clear",
                 status_after="last", watch=watch)
    want = []
    for k, (img, reqs) in enumerate(zip(frames, sets)):
        tb.beats(am.request_beats(reqs), port="s_req")
        tb.frame(img, port="s_axis", blank=first_blank if k == 0 else blank)
        tb.expect_beats(am.RESULT_WORDS * len(reqs), port="m_axis")
        words = [w for r in am.search_frame(img, reqs) for w in am.result_words(r)]
        last = [int(i % am.RESULT_WORDS == am.RESULT_WORDS - 1) for i in range(len(words))]
        want.append(np.array([[w, 0, t] for w, t in zip(words, last)], np.int64).reshape(-1, 3))
    return tb, want


# The SLAM host's build (``tarmac slam --backend rtl``): 11 x 11 patches, 32 requests a frame
# (the default map of 30 landmarks in one pass), 4 KiB of capture and 4096 positions per
# request (a 49 x 49 box, the host's box_max 24), frames up to 2047 pixels.
SLAM_CONFIG = dict(PW=11, PH=11, NREQ=32, CAP_AW=12, POS_AW=12, XW=11)


def search_rtl(frames, sets, config="p11", stalls="none", seed=1):
    """Results of the RTL per frame (lists of :class:`~tarmac.models.active_search.Result`)."""
    tb, _ = active_search_tb(config, frames, sets)
    # the wait for one result packet: the engine's clocks for every request of a set (the
    # results come in request order) plus the frame
    worst = max([sum(am.engine_cycles(r) for r in reqs) + img.size for img, reqs in zip(frames, sets)] + [0])
    res = tb.run(stalls, seed=seed, timeout_cycles=max(2_000_000, 2 * worst))
    if res.errors:
        raise RuntimeError(res.errors)
    return [[am.parse_result(f[i:i + am.RESULT_WORDS, 0]) for i in range(0, len(f), am.RESULT_WORDS)]
            for f in res.frames["m_axis"]]


def slam_searcher(config=None):
    """A ``searcher(img, reqs) -> results`` for the SLAM host on the RTL (``config``: default
    :data:`SLAM_CONFIG`): one simulation a frame; a frame with more requests than the build's
    NREQ slots is sent again for the rest (each pass is one frame of the core)."""
    config = dict(SLAM_CONFIG if config is None else config)
    nreq = int(config["NREQ"])

    def searcher(img, reqs):
        if not reqs:
            return []
        chunks = [reqs[k:k + nreq] for k in range(0, len(reqs), nreq)]
        out = search_rtl([img] * len(chunks), chunks, config=config)
        return [r for rs in out for r in rs]

    return searcher
