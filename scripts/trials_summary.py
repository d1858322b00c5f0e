#!/usr/bin/python3
"""What a trained network's grasps are made of: a summary of `ilgm learn --trials N
--trials-csv FILE`.

    /usr/bin/python3 scripts/trials_summary.py FILE.csv [FILE.csv ...]

Per file (one learner each) and pooled: outcomes of the traced test trials; of the successful
ones the grasp types, how often the palm is a contact and whether it touches or acts as a
virtual finger (with its distance from the palm centre), whether the fingers push the object
away from the palm (their net normal force along the palm normal, at unit magnitudes), how many
hold a pinch (thumb distal segment with the index or middle distal segment), and how many would
be stable without the palm (E without it below the preset's costThreshold, given as THRESHOLD=
after the files, default 0.8).
"""
import sys

import pandas as pd

files = [a for a in sys.argv[1:] if "=" not in a]
threshold = float(next((a.split("=")[1] for a in sys.argv[1:] if a.startswith("THRESHOLD=")), 0.8))
d = pd.concat([pd.read_csv(f).assign(file=f) for f in files], ignore_index=True)
s = d[d["outcome"] == "success"].copy()
parts = s["parts"].fillna("")
s["pinch"] = parts.str.contains("thumb_distal") & (parts.str.contains("index_distal")
                                                   | parts.str.contains("middle_distal"))
print(f"{len(d)} traced trials in {len(files)} file(s); outcomes:")
print((d["outcome"].value_counts(normalize=True) * 100).round(1).to_string())
print(f"\n{len(s)} successes; grasp types (%):")
print((s["grasp_type"].value_counts(normalize=True) * 100).round(1).to_string())
print("\npalm among the successes (%):")
print((s["palm"].value_counts(normalize=True) * 100).round(1).to_string())
v = s[s["palm"] != "none"]
print(f"\npalm distance from the palm centre (mu), 10/50/90 %: "
      f"{v['palm_distance_mu'].quantile([0.1, 0.5, 0.9]).round(0).tolist()}")
print(f"fingers push the object away from the palm: {100 * (s['finger_push_along_palm'] > 0).mean():.1f} %")
print(f"a pinch among the contacts: {100 * s['pinch'].mean():.1f} %")
print(f"stable without the palm (E < {threshold}): "
      f"{100 * (s['E_without_palm'] < threshold).mean():.1f} %")
by = s.groupby("grasp_type").agg(n=("trial", "size"), pinch=("pinch", "mean"),
                                 stable_without_palm=("E_without_palm",
                                                      lambda e: (e < threshold).mean()))
print("\nper grasp type:")
print(by.round(3).to_string())
