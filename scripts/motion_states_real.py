#!/usr/bin/env python3
"""The body's acceleration as filter states on the bundled real logs, against the default model.

For each bundled log (the five MPU-9150 units, Xsens, imucal) `pemcal calibrate` runs its config
with model.free: auto twice: the default selection, and the same candidates with
motion.acceleration_log_sd (the states, with motion.log_time_constant) tried after initial_tilt.
Printed (Markdown): the blocks each keeps, the final costs V (negative log-likelihood), 2 (V_default
- V_motion) against BIC's penalty (dof difference x ln n), the motion estimates s_h, s_v, tau, and
the largest change of an entry of D and of b_a in the motion fit's standard errors.

  scripts/motion_states_real.py [--pemcal build/pemcal]
"""
import argparse
import math
import os
import re
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LOGS = [("configs/accgyro.yaml", "data/mikoff_mpu9150/imu%d.csv" % i) for i in range(5)] + [
    ("configs/real/xsens.yaml", None), ("configs/real/imucal_ferraris.yaml", None)]
CANDIDATES = ("[gyroscope.bias, initial_tilt, motion.acceleration_log_sd, accelerometer.lever_arm, "
              "gyroscope.gain_misalignment, accelerometer.motion_noise_log_sd]")
DOF = {"gyroscope.bias": 3, "initial_tilt": 2, "accelerometer.lever_arm": 3,
       "gyroscope.gain_misalignment": 6, "accelerometer.motion_noise_log_sd": 1,
       "motion.acceleration_log_sd": 2, "motion.log_time_constant": 1}
SHORT = {"gyroscope.bias": "b_g", "initial_tilt": "tilt", "accelerometer.lever_arm": "r",
         "gyroscope.gain_misalignment": "G", "accelerometer.motion_noise_log_sd": "s_m",
         "motion.acceleration_log_sd": "motion", "motion.log_time_constant": None}


def variant(config, work, name, motion):
    """CONFIG with free: auto (and the motion candidate), its relative data path made absolute."""
    text = open(os.path.join(ROOT, config)).read()
    free = "  free: auto\n" + ("  select:\n    candidates: %s\n" % CANDIDATES if motion else "")
    text = re.sub(r"^  free:.*\n(    - .*\n)*", lambda m: free, text, count=1, flags=re.M)
    base = os.path.dirname(os.path.join(ROOT, config))
    text = re.sub(r"^(  path: )(\S+)", lambda m: m.group(1) + os.path.normpath(
        os.path.join(base, m.group(2))), text, count=1, flags=re.M)
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def numbers(text, key):
    """The numbers of a `key: [...]` line (nested lists flattened)."""
    m = re.search(r"^\s*%s: (\[.*\])$" % re.escape(key), text, re.M)
    return [float(x) for x in re.findall(r"-?[0-9.]+(?:e-?[0-9]+)?", m.group(1))] if m else []


def fit(config, log, work):
    out = os.path.join(work, "result.yaml")
    cmd = [os.environ.get("PEMCAL", os.path.join(ROOT, "build", "pemcal")), "calibrate", config,
           "--output", out, "--threads", "1", "--accept-poor-fit"]
    if log:
        cmd += ["--data", os.path.join(ROOT, log)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    text = open(out).read() if os.path.exists(out) else ""
    if os.path.exists(out):
        os.remove(out)
    if not text:
        raise SystemExit("%s: no result (exit %d): %s" % (config, p.returncode, p.stderr[-400:]))
    r = {"cost": float(re.search(r"^cost: (\S+)$", text, re.M).group(1)),
         "samples": int(re.search(r"^  bic_samples: (\d+)$", text, re.M).group(1)),
         "selected": [s.strip() for s in re.search(r"^  selected: \[(.*)\]$", text, re.M)
                      .group(1).split(",")][2:]}
    acc = text[text.index("\nparameters:"):]
    r["D"] = numbers(acc, "gain_misalignment")[:9]
    r["b"] = numbers(acc, "bias")[:3]
    se = text[text.index("\nstandard_errors:"):] if "\nstandard_errors:" in text else ""
    r["D_se"] = numbers(se, "gain_misalignment")[:9]
    r["b_se"] = numbers(se, "bias")[:3]
    r["sd"] = numbers(acc, "acceleration_sd")
    m = re.search(r"^    time_constant: (\S+)$", acc, re.M)
    r["tau"] = float(m.group(1)) if m else None
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--pemcal", default=os.path.join(ROOT, "build", "pemcal"))
    args = ap.parse_args()
    os.environ["PEMCAL"] = args.pemcal
    print("| log | default keeps | with the motion candidate | 2 dV | BIC penalty | s_h, s_v (m/s^2) "
          "| tau (ms) | largest change of D, b_a (s.e.) |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as work:
        for config, log in LOGS:
            d = fit(variant(config, work, "default.yaml", False), log, work)
            m = fit(variant(config, work, "motion.yaml", True), log, work)
            short = lambda sel: ", ".join(SHORT[s] for s in sel if SHORT.get(s)) or "-"
            stat = 2.0 * (d["cost"] - m["cost"])
            extra = sum(DOF.get(b, 0) for b in m["selected"]) - sum(DOF.get(b, 0)
                                                                     for b in d["selected"])
            change = lambda a, b, se: max((abs(x - y) / s for x, y, s in zip(a, b, se) if s > 0),
                                          default=float("nan"))
            name = os.path.basename(log or config)
            motion = "motion.acceleration_log_sd" in m["selected"]
            print("| %s | %s | %s | %.1f | %.1f | %s | %s | %.2f, %.2f |" % (
                name, short(d["selected"]), short(m["selected"]), stat,
                extra * math.log(d["samples"]),
                "%.2f, %.2f" % tuple(m["sd"]) if motion else "-",
                "%.1f" % (1e3 * m["tau"]) if motion else "-",
                change(m["D"], d["D"], m["D_se"]), change(m["b"], d["b"], m["b_se"])))


if __name__ == "__main__":
    main()
