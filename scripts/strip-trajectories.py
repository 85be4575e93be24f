#!/usr/bin/env python3
"""Keeps of a ppdmetadump recording what the event recogniser reads, at a
lower rate: the training drives in models/chain/ (recorded through the whole
chain by tools/eval-events-sim.sh) are committed in this form, so that
scripts/train-events-model.sh rebuilds the bundled model without rendering.

    scripts/strip-trajectories.py METAS.jsonl OUT.jsonl [--fps 10]
"""
import json
import sys


def rounded(v, digits):
    return round(v, digits) if isinstance(v, float) else v


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    fps = float(argv[argv.index("--fps") + 1]) if "--fps" in argv else 10.0
    step = 1e9 / fps
    next_pts = None
    with open(argv[1]) as src, open(argv[2], "w") as out:
        for line in src:
            if not line.strip():
                continue
            r = json.loads(line)
            ego, pts = r.get("ego_motion"), r.get("pts")
            if not isinstance(ego, dict) or not isinstance(pts, (int, float)):
                continue
            # Frames at most `fps` a second; the stream's own times kept.
            if next_pts is not None and pts + 1e6 < next_pts:
                continue
            next_pts = (next_pts or pts) + step
            keep = {"pts": pts,
                    "ego_motion": {k: rounded(ego[k], 4) for k in
                                   ("valid", "x", "z", "yaw", "speed", "accel_long", "yaw_rate") if k in ego},
                    "tracks": [{k: rounded(t[k], 3) for k in
                                ("id", "class", "state", "ego_x", "ego_z", "ego_vx", "ego_vz", "world_x", "world_z")
                                if k in t} for t in (r.get("tracks") or [])]}
            out.write(json.dumps(keep, separators=(",", ":")) + "\n")


if __name__ == "__main__":
    main(sys.argv)
