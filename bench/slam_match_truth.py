"""Where do the matches the SLAM filter uses lie against the truth?  For each landmark, its true
3-D point is the depth truth at its birth pixel; every match is compared with the true projection
of that point at the match's frame (median offsets by depth, image half and frame range, share of
used matches more than 3 px off).  Diagnosis for docs/slam_results.md ("What limits it").

    .venv/bin/python bench/slam_match_truth.py SEQ_DIR ir 150 [ground_points=0.05 ground_sigma=0.02 ...]
"""
import os, sys, numpy as np, cv2
os.environ["TARMAC_SLAM_DEBUG"] = "1"
from tarmac.scene.sequence import load_sequence
from tarmac.slam.run import Slam, SlamConfig
seqd, camn, nf = sys.argv[1], sys.argv[2], int(sys.argv[3])
extra = dict(a.split("=") for a in sys.argv[4:])
seq = load_sequence(seqd); seq._n = nf
cfg = SlamConfig(camera=camn, **{k: float(v) for k, v in extra.items()})
sl = Slam(seq, cfg)
traj, dr, rows, lm = sl.run()
cal = seq.calib[camn]; K = np.asarray(cal.camera_matrix, float); dist = np.asarray(cal.dist_coeffs, float).ravel()
Tvc = seq.T_vehicle_camera[camn]
truth = {}
for k, m in lm.items():
    u, v = m["uv"]; f = m["born"]
    D = cv2.imread(f"{seqd}/truth/{camn}/{f:06d}_depth.tiff", -1)
    ray = np.array([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], 1.0])
    pd = cv2.projectPoints(ray[None], np.zeros(3), np.zeros(3), K, dist)[0].reshape(2)
    x, y = int(round(pd[0])), int(round(pd[1]))
    if not (0 <= x < D.shape[1] and 0 <= y < D.shape[0]) or D[y, x] <= 0: continue
    T = seq.poses[f] @ Tvc
    truth[m["id"]] = T[:3, :3] @ (ray * D[y, x]) + T[:3, 3]
res = []
for f, lid, mu, mv, pu, pv in sl.debug:
    if lid not in truth: continue
    T = np.linalg.inv(seq.poses[f] @ Tvc)
    pc = T[:3, :3] @ truth[lid] + T[:3, 3]
    tu, tv = K[0, 0] * pc[0] / pc[2] + K[0, 2], K[1, 1] * pc[1] / pc[2] + K[1, 2]
    res.append((f, lid, mu - tu, mv - tv, pc[2], mu))
r = np.array(res)
print("matches", len(r), "with truth; residual measured-true: mean du %.3f dv %.3f, median |d| %.2f px" % (r[:, 2].mean(), r[:, 3].mean(), np.median(np.hypot(r[:, 2], r[:, 3]))))
for lo, hi in [(0, 5), (5, 10), (10, 20), (20, 50), (50, 1e9)]:
    m = (r[:, 4] >= lo) & (r[:, 4] < hi)
    if m.any(): print(f"  depth {lo}-{hi}: n {m.sum()} du {np.median(r[m,2]):.3f} dv {np.median(r[m,3]):.3f} |d|>3px {np.mean(np.hypot(r[m,2],r[m,3])>3):.2f}")
for side in [(0, 0.5), (0.5, 1)]:
    m = (r[:, 5] >= side[0] * cal.image_size[0]) & (r[:, 5] < side[1] * cal.image_size[0])
    print(f"  image x {side}: n {m.sum()} du {np.median(r[m,2]):.3f} dv {np.median(r[m,3]):.3f}")
# per frame median du over time
for f0 in range(0, nf, 15):
    m = (r[:, 0] >= f0) & (r[:, 0] < f0 + 15)
    if m.any(): print(f"  frames {f0}-{f0+15}: n {m.sum()} med du {np.median(r[m,2]):.2f} dv {np.median(r[m,3]):.2f}")
used = np.array([(int(f), int(l)) in sl.debug_used for f, l in r[:, :2]])
print("used", used.sum(), "of", len(r), "; |d|>3px among used %.2f, among rejected %.2f" % (np.mean(np.hypot(r[used,2], r[used,3]) > 3), np.mean(np.hypot(r[~used,2], r[~used,3]) > 3)))
ru = r[used]
for f0 in range(0, nf, 15):
    m = (ru[:, 0] >= f0) & (ru[:, 0] < f0 + 15)
    if m.any(): print(f"  used frames {f0}-{f0+15}: n {m.sum()} med du {np.median(ru[m,2]):.2f} dv {np.median(ru[m,3]):.2f} bad {np.mean(np.hypot(ru[m,2],ru[m,3])>3):.2f}")
