#!/usr/bin/env python3
"""configs/accgyro.yaml on simulated motion profiles (the lever-arm figures of docs/model.md).

For each profile and seed: `pemcal simulate` writes a log and its truth, `pemcal calibrate
configs/accgyro.yaml --data LOG` fits it, and the fit is compared with the truth. Printed per
profile: the RMS over seeds of the largest error of D D^T (free of the frame gauge D -> D Q) and
of b_a (m/s^2), the mean NIS range, the misfit-gate verdicts and how often each block was kept.

  scripts/motion_sweep.py [--pemcal build/pemcal] [--seeds 1-10] [--config CONFIG.yaml]
                          [--gyro-range RAD_S] [--acc-range M_S2] [PROFILE ...]

Profiles: poster_lever, ferraris102_fast, ferraris100_vfast, ferraris50_fast (default: all).
--pemcal names another build (e.g. an earlier commit's) to compare with; --config another
config (default configs/accgyro.yaml). --gyro-range / --acc-range clip the simulated log at
+-that value on every axis, as a sensor with that range would (docs/model.md, "Clipped sensors").
"""
import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def turns(axes, angle, duration, rest):
    p = [{"rest": 3.0}]
    for a in axes:
        p += [{"turn": a, "angle_deg": angle, "duration": duration}, {"rest": rest}]
    return p


def ferraris(per_90deg, rest):
    """11 turns of 90-360 deg putting gravity along +-x, +-y, +-z; per_90deg s per 90 deg."""
    p = [{"rest": 3.0}]
    for a, angle in [("x", 90), ("x", 90), ("x", 90), ("x", 90), ("y", 90), ("y", 180), ("y", 90),
                     ("z", 360), ("y", 90), ("x", 360), ("z", 360)]:
        p += [{"turn": a, "angle_deg": angle, "duration": per_90deg * angle / 90.0},
              {"rest": rest}]
    return p


G = [[1.01, 0.004, -0.003], [-0.002, 0.99, 0.005], [0.003, -0.004, 1.015]]
PROFILES = {
    "poster_lever": dict(rate=100, profile=turns("xyz", 360, 4.0, 2.0), lever=[0.06, -0.05, 0.05]),
    "ferraris102_fast": dict(rate=102.4, profile=ferraris(0.25, 1.5), gyro_gain=G,
                             lever=[0.03, 0.04, 0.02]),
    "ferraris100_vfast": dict(rate=100, profile=ferraris(0.2, 1.5), gyro_gain=G,
                              lever=[0.05, -0.03, 0.04]),
    "ferraris50_fast": dict(rate=50, profile=ferraris(0.3, 1.5), gyro_gain=G,
                            lever=[0.03, 0.04, 0.02]),
}


def sim_config(spec, seed):
    gyro = {"bias": [0.01, -0.02, 0.005]}
    if "gyro_gain" in spec:
        gyro["gain_misalignment"] = spec["gyro_gain"]
    sim = {"seed": seed, "sample_rate_hz": spec["rate"], "initial_orientation_deg": [3, -2, 10],
           "profile": spec["profile"], "turn_shape": "smooth", "lever_arm_m": spec["lever"],
           "noise": {"accelerometer_sigma": 0.03, "gyroscope_sigma": 0.005},
           "truth": {"accelerometer": {"gain_misalignment": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                                       "bias": [0, 0, 0]}, "gyroscope": gyro},
           "random_truth": {"gain_sigma": 0.03, "acc_bias_sigma": 0.2, "gyro_bias_sigma": 0.01}}
    # JSON is YAML: the config as pemcal reads it.
    return json.dumps({"data": {"path": "unused.csv"},
                       "model": {"name": "accgyro", "gravity": 9.81,
                                 "free": ["accelerometer.gain_misalignment", "accelerometer.bias"]},
                       "simulation": sim, "output": {"path": "unused.yaml"}})


def flow_value(text, section, key):
    """The flow-style value of `key` under the top-level `section` of a pemcal YAML file."""
    block = re.search(r"^%s:\n((?:[ ].*\n)+)" % section, text, re.M).group(1)
    return json.loads(re.search(r"^\s+%s: (.*)$" % key, block, re.M).group(1))


def accelerometer(text, section):
    block = re.search(r"^%s:\n  accelerometer:\n((?:    .*\n)+)" % section, text, re.M).group(1)
    get = lambda k: json.loads(re.search(r"^    %s: (.*)$" % k, block, re.M).group(1))
    return get("gain_misalignment"), get("bias")


def matmul_t(a):
    return [[sum(a[i][k] * a[j][k] for k in range(3)) for j in range(3)] for i in range(3)]


def clip(path, acc_range, gyro_range):
    """Clips the log's accelerometer and gyroscope columns at +-range; the clipped sample count."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    count = 0
    for row in rows[1:]:
        for j, limit in ((1, acc_range), (2, acc_range), (3, acc_range),
                         (4, gyro_range), (5, gyro_range), (6, gyro_range)):
            v = float(row[j])
            if limit is not None and abs(v) > limit:
                row[j] = repr(math.copysign(limit, v))
                count += 1
    with open(path, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)
    return count


def run(pemcal, name, seed, work, config, acc_range=None, gyro_range=None):
    base = os.path.join(work, "%s_%d" % (name, seed))
    with open(base + ".sim.yaml", "w") as f:
        f.write(sim_config(PROFILES[name], seed))
    subprocess.run([pemcal, "simulate", base + ".sim.yaml", "--output", base + ".csv", "--truth",
                    base + ".truth.yaml", "--seed", str(seed)], check=True, capture_output=True)
    clipped = clip(base + ".csv", acc_range, gyro_range) if acc_range or gyro_range else 0
    p = subprocess.run([pemcal, "calibrate", config, "--data", base + ".csv", "--output",
                        base + ".result.yaml"], capture_output=True, text=True)
    result = open(base + ".result.yaml").read()
    truth = open(base + ".truth.yaml").read()
    D, b = accelerometer(result, "parameters")
    Dt, bt = accelerometer(truth, "parameters")
    DDt, DDt_true = matmul_t(D), matmul_t(Dt)
    selected = re.search(r"^  selected: \[(.*)\]$", result, re.M)
    return {"exit": p.returncode, "clipped": clipped,
            "dd": max(abs(DDt[i][j] - DDt_true[i][j]) for i in range(3) for j in range(3)),
            "db": max(abs(b[i] - bt[i]) for i in range(3)),
            "nis": float(re.search(r"^  mean_nis: (\S+)", result, re.M).group(1)),
            "verdict": re.search(r'^    verdict: "(\w+)"', result, re.M).group(1),
            "kept": [s.strip() for s in selected.group(1).split(",")] if selected else []}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--pemcal", default=os.path.join(ROOT, "build", "pemcal"))
    ap.add_argument("--seeds", default="1-10", help="first-last")
    ap.add_argument("--config", default=os.path.join(ROOT, "configs", "accgyro.yaml"))
    ap.add_argument("--gyro-range", type=float, help="clip the gyroscope at +-this (rad/s)")
    ap.add_argument("--acc-range", type=float, help="clip the accelerometer at +-this (m/s^2)")
    ap.add_argument("profiles", nargs="*", default=list(PROFILES))
    args = ap.parse_args()
    first, last = (int(x) for x in args.seeds.split("-"))
    with tempfile.TemporaryDirectory() as work:
        for name in args.profiles:
            rows = [run(args.pemcal, name, s, work, os.path.abspath(args.config), args.acc_range,
                        args.gyro_range) for s in range(first, last + 1)]
            rms = lambda k: math.sqrt(sum(r[k] ** 2 for r in rows) / len(rows))
            kept = {}
            for r in rows:
                for block in r["kept"]:
                    kept[block] = kept.get(block, 0) + 1
            print("%s: %d logs (%d clipped values), exits %s; largest error RMS: D D^T %.5f, "
                  "b_a %.4f m/s^2; mean NIS %.2f-%.2f; gate %s; kept %s" %
                  (name, len(rows), sum(r["clipped"] for r in rows),
                   sorted({r["exit"] for r in rows}), rms("dd"), rms("db"),
                   min(r["nis"] for r in rows), max(r["nis"] for r in rows),
                   sorted({r["verdict"] for r in rows}),
                   ", ".join("%s %d" % kv for kv in sorted(kept.items()))))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
