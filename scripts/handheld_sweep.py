#!/usr/bin/env python3
"""The simulated hand-held configs (configs/handheld/*.yaml) over seeds, as a user runs them.

For each config and seed: `pemcal simulate CONFIG --seed S` writes a log and its truth, and
`pemcal calibrate` fits it three times: with the config's model (free: auto), with the same
selection trying the body's acceleration states too (motion: model.select.candidates with
motion.acceleration_log_sd after initial_tilt) and with the plain model (free:
[accelerometer.gain_misalignment, accelerometer.bias]). A run whose fit is refused (exit 7,
no result written) is fitted again with --accept-poor-fit for its estimate. Printed: a Markdown
table per config and model of the exit statuses, the `diagnostics.model_fit.verdict`s, the RMSE
over seeds and elements of D and of b_a (m/s^2) against the truth, and how often each extra block
was kept.

  scripts/handheld_sweep.py [--pemcal build/pemcal] [--seeds 1-20] [CONFIG.yaml ...]
"""
import argparse
import collections
import glob
import math
import os
import re
import subprocess
import sys
import tempfile

from motion_sweep import accelerometer

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLAIN = "  free: [accelerometer.gain_misalignment, accelerometer.bias]\n"
MOTION = ("  free: auto\n  select:\n    candidates: [gyroscope.bias, initial_tilt, "
          "motion.acceleration_log_sd, accelerometer.lever_arm, gyroscope.gain_misalignment, "
          "accelerometer.motion_noise_log_sd]\n")


def variant_config(config, work, model, free):
    """The config with another `free` (its data and output paths are given on the command line)."""
    text = open(config).read()
    text, n = re.subn(r"^  free: auto.*\n", lambda m: free, text, flags=re.M)
    if n != 1:
        sys.exit("%s: no 'free: auto' line in its model section" % config)
    path = os.path.join(work, model + "_" + os.path.basename(config))
    with open(path, "w") as f:
        f.write(text)
    return path


def calibrate(pemcal, config, log, result):
    p = subprocess.run([pemcal, "calibrate", config, "--data", log, "--output", result,
                        "--threads", "1"], capture_output=True, text=True)
    if not os.path.exists(result):
        subprocess.run([pemcal, "calibrate", config, "--data", log, "--output", result,
                        "--threads", "1", "--accept-poor-fit"], capture_output=True, text=True)
    if not os.path.exists(result):
        return {"exit": p.returncode, "verdict": "none", "D": None, "b": None, "kept": []}
    text = open(result).read()
    D, b = accelerometer(text, "parameters")
    verdict = re.search(r'^  model_fit:\n    verdict: "(\w+)"', text, re.M)
    selected = re.search(r"^  selected: \[(.*)\]$", text, re.M)
    kept = [s.strip() for s in selected.group(1).split(",")][2:] if selected else []
    os.remove(result)
    return {"exit": p.returncode, "verdict": verdict.group(1) if verdict else "none", "D": D,
            "b": b, "kept": kept}


def summary(rows, truths):
    exits = collections.Counter(r["exit"] for r in rows)
    verdicts = collections.Counter(r["verdict"] for r in rows)
    kept = collections.Counter(k for r in rows for k in r["kept"])
    dD, db = [], []
    for r, (Dt, bt) in zip(rows, truths):
        if r["D"] is None:
            continue
        dD += [r["D"][i][j] - Dt[i][j] for i in range(3) for j in range(3)]
        db += [r["b"][i] - bt[i] for i in range(3)]
    rmse = lambda e: math.sqrt(sum(x * x for x in e) / len(e)) if e else float("nan")
    fmt = lambda c: ", ".join("%s: %d" % kv for kv in sorted(c.items()))
    return "%s | %s | %.4f | %.4f | %s" % (fmt(exits), fmt(verdicts), rmse(dD), rmse(db),
                                           fmt(kept) or "-")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--pemcal", default=os.path.join(ROOT, "build", "pemcal"))
    ap.add_argument("--seeds", default="1-20", help="first-last")
    ap.add_argument("configs", nargs="*",
                    default=sorted(glob.glob(os.path.join(ROOT, "configs", "handheld", "*.yaml"))))
    args = ap.parse_args()
    first, last = (int(x) for x in args.seeds.split("-"))
    print("| config | model | exit status | model_fit.verdict | RMSE D | RMSE b_a (m/s^2) | "
          "extra blocks kept |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as work:
        for config in args.configs:
            config = os.path.abspath(config)
            models = {"auto": config,
                      "motion": variant_config(config, work, "motion", MOTION),
                      "plain": variant_config(config, work, "plain", PLAIN)}
            rows = {m: [] for m in models}
            truths = []
            for seed in range(first, last + 1):
                log = os.path.join(work, "log.csv")
                truth = os.path.join(work, "truth.yaml")
                subprocess.run([args.pemcal, "simulate", config, "--output", log, "--truth", truth,
                                "--seed", str(seed)], check=True, capture_output=True)
                truths.append(accelerometer(open(truth).read(), "parameters"))
                for m, path in models.items():
                    rows[m].append(calibrate(args.pemcal, path, log,
                                             os.path.join(work, "result.yaml")))
            name = os.path.relpath(config, ROOT)
            for m in models:
                print("| %s | %s | %s |" % (name, m, summary(rows[m], truths)))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
