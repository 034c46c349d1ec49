#!/bin/bash
# Every shipped level (or those in $LEVELS) won and lost through the exact-replay path (docs/gameplay.md):
# for each level and policy, a headless episode with its inputs saved, then the same rows
# in the window under Xvfb (low preset, 480x270, end screenshot), and one line comparing
# the window's final world with the headless episode's. Run it in an empty folder:
#     mkdir -p /tmp/replays && cd /tmp/replays && bash /path/to/umbra/bench/replay_all.sh
set -u
for lv in ${LEVELS:-tutorial granary gallery cellar archive warehouse decoy gatehouse courtyard stress}; do
  for pol in planner capture; do
    umbra sim $lv --policy $pol --episodes 1 --save-inputs $lv-$pol.npy --json $lv-$pol.json > $lv-$pol.sim.txt 2>/dev/null
    timeout 400 xvfb-run -a -s "-screen 0 1280x800x24" umbra play $lv --replay $lv-$pol.npy --quality low --size 480x270 --exit-on-end --screenshot-at-end --screenshot-dir shots-$lv-$pol --log $lv-$pol.play.json > $lv-$pol.play.txt 2>&1
    python - "$lv" "$pol" <<'PY'
import json, sys
lv, pol = sys.argv[1], sys.argv[2]
s = json.load(open(f"{lv}-{pol}.json"))
ep = s["episodes"][0] if isinstance(s, dict) and "episodes" in s else (s[0] if isinstance(s, list) else s)
p = json.load(open(f"{lv}-{pol}.play.json"))
f = p["final"]
same = (f["status"] == ep["status"] and f["frame"] == ep["steps"] and abs(f["time"] - ep["time"]) < 1e-9)
print(f"{lv} {pol}: headless {ep['status']} {ep['time']:.2f} s ({ep['steps']}) | window {f['status']} {f['time']:.2f} s ({f['frame']}) same={same} fps={p['fps']:.1f} shots={p['screenshots']}")
PY
  done
done
