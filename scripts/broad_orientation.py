#!/usr/bin/env python3
"""Orientation error of a filtered attitude against a BROAD reference.

usage: broad_orientation.py ORIENTATION.csv REFERENCE.csv

ORIENTATION.csv: `pemcal calibrate` output.orientation_csv with
output.orientation_frame: east_north_up (t,qw,qx,qy,qz,...), one row per
log sample. REFERENCE.csv: the trial's motion-capture orientation
(columns qw,qx,qy,qz,moving, read by name: others such as px,py,pz are
ignored; data/broad/PROVENANCE.md), IMU to east-north-up with north the
magnetic north, empty where the markers were not seen.

BROAD's error definitions (Laidig et al. 2021): q_err = q_est * q_ref^-1
(earth frame); total = 2 acos|w|, heading = 2 atan(|z / w|), inclination =
2 acos(sqrt(w^2 + z^2)); root mean square over the samples flagged moving
that have a reference. Prints "total heading inclination" in degrees.
"""
import csv
import math
import sys


def read(path, columns):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        try:
            out.append([float(r[c]) for c in columns])
        except (ValueError, TypeError):
            out.append(None)
    return out, rows


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    est, _ = read(sys.argv[1], ["qw", "qx", "qy", "qz"])
    ref, ref_rows = read(sys.argv[2], ["qw", "qx", "qy", "qz"])
    if len(est) != len(ref):
        sys.exit("%s has %d rows, %s %d: not the same log" % (sys.argv[1], len(est), sys.argv[2], len(ref)))
    sums = [0.0, 0.0, 0.0]
    n = 0
    for e, r, row in zip(est, ref, ref_rows):
        if e is None or r is None or row.get("moving", "0") not in ("1", "1.0", "True"):
            continue
        # q_err = e * conj(r)
        w1, x1, y1, z1 = e
        w2, x2, y2, z2 = r[0], -r[1], -r[2], -r[3]
        w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
        z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
        total = 2.0 * math.acos(min(1.0, abs(w)))
        heading = 2.0 * math.atan(abs(z / w)) if w != 0 else math.pi
        inclination = 2.0 * math.acos(min(1.0, math.sqrt(w * w + z * z)))
        for i, v in enumerate((total, heading, inclination)):
            sums[i] += v * v
        n += 1
    if n == 0:
        sys.exit("no moving sample with a reference")
    rmse = [math.degrees(math.sqrt(s / n)) for s in sums]
    print("%.2f %.2f %.2f" % tuple(rmse))


if __name__ == "__main__":
    main()
