"""Per controller, its mean difference from the tuned PID over the five flights of a tank test.

Usage, from the repository root: python results/tank-test/against_pid.py results/tank-test/metrics.json
(the per-seed table of results/tank-test/README.md)."""
import collections
import json
import sys

import numpy as np

with open(sys.argv[1]) as f:
    m = json.load(f)
pid = {f["condition"]: f for f in m["flights"] if f["label"] == "PID (tuned)"}
rows = collections.defaultdict(list)
for f in m["flights"]:
    if f["label"].startswith("PID"):
        continue
    p = pid[f["condition"]]
    rows[(f["label"], f["controller"].split("actors/")[-1])].append(
        [f[k] - p[k] for k in ("depth_error_m", "pitch_error_rad", "roll_error_rad", "thrust_abs_mean_n",
                               "time_to_depth_s")])
for k, v in rows.items():
    a = np.array(v)
    print(f"{k[0]:18s} {k[1]:12s} mean diff vs PID: depth {a[:, 0].mean():+.4f} m "
          f"pitch {a[:, 1].mean():+.4f} roll {a[:, 2].mean():+.4f} rad thrust {a[:, 3].mean():+.2f} N "
          f"ttd {a[:, 4].mean():+.3f} s")
