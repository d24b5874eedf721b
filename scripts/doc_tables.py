#!/usr/bin/env python3
"""Prints the measured tables of docs/*.md that no single pemcal command prints as they are.

Each TABLE runs pemcal or a test binary of the release build (build/) from the repository root and
prints its figures as a Markdown table; scripts/regenerate_docs.py puts them into the documents.

    python3 scripts/doc_tables.py TABLE [ARGS]

Tables:
  experiment CONFIG [ARGS]   pemcal experiment CONFIG ARGS into a temporary folder; prints PREFIX.md
  compare CONFIG             pemcal compare CONFIG; prints its table
  recovery                   AccGyroMonteCarlo.* (tests/models/accgyro_recovery_test.cc)
  joint_ml                   AccGyroJointMl.MonteCarlo* (tests/models/accgyro_joint_ml_test.cc)
  identifiability            IdentifiabilityThreshold.* (tests/models/identifiability_threshold_test.cc)
  model_selection            ModelSelectionMonteCarlo.* (tests/models/model_selection_study_test.cc)
  sandwich                   SandwichMonteCarlo.* (tests/models/accgyro_sandwich_test.cc)
  robust                     RobustMonteCarlo.* with PEMCAL_ROBUST_MC_RUNS=50
                             (tests/models/accgyro_robust_test.cc)
  default_config             DefaultConfigOnRealLogs.* (tests/models/default_config_real_test.cc)
  real_recordings            RealRecordings*: rest norms and tilt (tests/models/real_recordings_test.cc)
  bundled_example            MPU-9150 #1: three configs against Mikov et al.'s unit #1 (two tables)
  xsens                      configs/real/xsens.yaml against imu_tk's published result (two tables)
  mikov                      the five MPU-9150 units against Mikov et al.'s table (two tables)
  broad_default              configs/real/broad_default.yaml on BROAD's bundled trials
                             (scripts/broad_orientation.py against the motion capture)
  broad_magnetometer         configs/magnetometer.yaml on BROAD's bundled trials, and with D, b_a free
  broad_motion               configs/magnetometer.yaml on BROAD's eight trials, with the motion states
  magnetometer_study RUNS huang|handheld
                             build/bench/magnetometer_benchmark --study RUNS VARIANT
  imucal                     imucal's session against imucal's calibration (real_recordings_test)
  whole_process              scripts/time_process.sh on three configs, 1 and 2 threads, and pemcal list
  per_sample                 build/bench/cost_benchmark: time per sample, 12-33 free parameters
  check_simulated            CheckSimulated.* (tests/apps/check_simulated_test.cc)
"""
import os
import re
import sys
import tempfile

from doc_tables_common import BUILD, SHORT_BLOCKS, gtest, need, run, table
from doc_tables_real import (broad_default, broad_magnetometer, broad_motion, bundled_example, imucal,
                             magnetometer_study, mikov, xsens)


def experiment(args):
    with tempfile.TemporaryDirectory() as work:
        prefix = os.path.join(work, "table")
        run([os.path.join(BUILD, "pemcal"), "experiment"] + args + ["--output", prefix])
        with open(prefix + ".md", encoding="utf-8") as f:
            print(f.read())


def compare(args):
    with tempfile.TemporaryDirectory() as work:
        print(run([os.path.join(BUILD, "pemcal"), "compare"] + args +
                  ["--output-prefix", os.path.join(work, "compare")]))


def recovery(_):
    out = gtest("models/accgyro_recovery_test", "AccGyroMonteCarlo.*")
    number = r"([-0-9.e+]+)"
    line = (r"RMSE D %s \(bound %s, ratio %s\), b_a %s m/s\^2 \(bound %s, ratio %s\)" %
            ((number,) * 6))
    known = need(r"^known nuisance, (\d+) runs: " + line, out, "recovery")[0]
    estimated = need(r"^estimated nuisance \((all rests|first rest)\), (\d+) runs: " + line, out,
                     "recovery")
    labels = {"all rests": "from all rests (default)",
              "first rest": "from the first rest only (the poster's procedure)"}
    rows = [["known (truth)", known[0], known[1], known[4], "%s, %s" % (known[2], known[5]),
             "%s, %s" % (known[3], known[6])]]
    rows += [[labels[e[0]], e[1], e[2], e[5], "%s, %s" % (e[3], e[6]), "%s, %s" % (e[4], e[7])]
             for e in estimated]
    table(["nuisance parameters", "runs", "RMSE D", "RMSE b_a (m/s^2)",
           "root-mean Fisher bound D, b_a (known nuisance)", "ratio to the bound"], rows)


def joint_ml(_):
    out = gtest("models/accgyro_joint_ml_test", "AccGyroJointMl.MonteCarlo*")
    found = need(r"^joint ML, (\d+) runs: (.+?)\s+RMSE ([-0-9.e+]+)\s+bound ([-0-9.e+]+)\s+"
                 r"ratio ([-0-9.e+]+)", out, "joint_ml")
    table(["block"] + [f[1].replace("offdiag", "off-diag") for f in found],
          [["RMSE / bound"] + [f[4] for f in found]])


def identifiability(_):
    out = gtest("models/identifiability_threshold_test", "IdentifiabilityThreshold.*")
    found = need(r"^(.+?)\s+(weak|good)\s+smallest scaled eigenvalue (\S+) \((.*)\)$", out,
                 "identifiability")
    table(["recording", "weak or good", "smallest scaled eigenvalue", "fit status"],
          [[f[0], f[1], f[2], f[3]] for f in found])


def model_selection(_):
    out = gtest("models/model_selection_study_test", "ModelSelectionMonteCarlo.*")
    found = need(r"^(.+?)\s+RMSE D ([-0-9.e+]+) \(bound [-0-9.e+]+, ([0-9.]+x)[^)]*\)\s+b_a ([-0-9.e+]+) "
                 r"m/s\^2 \(bound [-0-9.e+]+, ([0-9.]+x)[^)]*\)(.*)\n\s+chosen:(.*)$", out, "model_selection")
    rows = []
    for name, d, dx, b, bx, extra, chosen in found:
        chosen = "; ".join("%s %s" % (SHORT_BLOCKS.get(c.split()[0], c.split()[0]), c.split()[1])
                           for c in chosen.strip().rstrip(";").split("; ") if c)
        extra = extra.strip()
        rows.append([name, "%s (%s)" % (d, dx), "%s (%s)" % (b, bx),
                     chosen + ("; " + extra if extra else "")])
    rows += [[m[0], m[1], m[2], ""] for m in re.findall(
        r"^(90 deg turns, robust config) RMSE D ([-0-9.e+]+), b_a ([-0-9.e+]+) m/s\^2", out, re.M)]
    table(["logs, config", "RMSE D (x bound)", "RMSE b_a, m/s^2 (x bound)", "chosen (runs)"], rows)


def sandwich(_):
    out = gtest("models/accgyro_sandwich_test", "SandwichMonteCarlo.*")
    pair = r"([0-9.]+) \(([0-9.]+)\)"
    g = need(r"^\s+gaussian\s+fisher %s\s+sandwich %s$" % (pair, pair), out, "sandwich")[0]
    t = need(r"^\s+student_t\s+fisher %s\s+sandwich %s\s+sandwich with the weights' derivative %s$"
             % (pair, pair, pair), out, "sandwich")[0]
    table(["fit", "standard errors", "coverage", "mean (error / SE)^2"], [
        ["plain Gaussian", "Fisher", g[0], g[1]],
        ["plain Gaussian", "sandwich (Fisher bread)", g[2], g[3]],
        ["Student-t (nu = 4)", "Fisher, frozen weights", t[0], t[1]],
        ["Student-t", "sandwich, frozen-weights Fisher as bread", t[2], t[3]],
        ["Student-t", "sandwich, the weights' derivative in the bread (reported)", t[4], t[5]]])


def robust(_):
    out = gtest("models/accgyro_robust_test", "RobustMonteCarlo.*", {"PEMCAL_ROBUST_MC_RUNS": "50"})
    lines = out.split("\n")
    start = [i for i, l in enumerate(lines) if l.startswith("condition ")]
    if not start:
        sys.exit("robust: no table in the test's output")
    rows = []
    for line in lines[start[0]:]:
        cells = [c.strip() for c in line.split(" | ")]
        if len(cells) < 2:
            break
        rows.append([re.sub(r"\((\S+) (\S+)\)", r"(\1, \2)", c) for c in cells])
    table(rows[0], rows[1:])


LOG_NAMES = {"xsens": "Xsens (imu_tk)", "imucal": "imucal session"}


def log_name(name):
    m = re.match(r"mpu9150_(\d)$", name)
    return "MPU-9150 #%d" % (int(m.group(1)) + 1) if m else LOG_NAMES.get(name, name)


def default_config(_):
    out = gtest("models/default_config_real_test", "*DefaultConfigOnRealLogs.*")
    found = need(r"^(.+?): (\d+) rests; norm spread ([0-9.]+) m/s\^2, static fit ([0-9.]+) "
                 r"\(([0-9.]+x)\); mean NIS ([0-9.]+), max autocorrelation ([0-9.]+) \((.+?)\); "
                 r"model: (.*)$", out, "default_config")
    rows = []
    for f in found:
        kept = [SHORT_BLOCKS.get(b, b) for b in f[8].split(", ")]
        rows.append([log_name(f[0])] + list(f[1:8]) +
                     [", ".join(b for b in kept if b not in ("D", "b_a"))])
    table(["log", "rests", "default config", "static fit", "ratio", "mean NIS",
           "max autocorrelation", "model fit", "model chosen (beyond D, b_a)"], rows)


REAL_LOGS = [("xsens", "Xsens (imu_tk)", "configs/real/xsens.yaml")] + [
    ("imu%d" % u, "MPU-9150 #%d" % (u + 1), "configs/real/mpu9150_imu%d.yaml" % u) for u in (1, 2, 3, 4)] + [
    ("imucal_annotated", "imucal session", "configs/real/imucal_ferraris.yaml")]


def real_recordings(_):
    out = gtest("models/real_recordings_test", "*RealRecordings*")
    norms = need(r"^(.+?): RMS deviation of the rest norms from g: raw ([0-9.]+), pemcal ([0-9.]+), "
                 r"peer ([0-9.]+) m/s\^2", out, "real_recordings")
    tilts = dict((f[0], f[1:]) for f in re.findall(
        r"^(.+?): tilt carried from rest to rest, RMS error: gyroscope gain I ([0-9.]+), "
        r"pemcal ([0-9.]+), peer ([0-9.]+) deg", out, re.M))
    rows = []
    for source, raw, ours, peer in norms:
        order, name, config = len(REAL_LOGS), source, ""
        for i, (key, label, path) in enumerate(REAL_LOGS):
            if key in source:
                order, name, config = i, label, "`%s`" % path
        tilt = ["%s deg" % t for t in tilts[source]] if source in tilts else ["", "", ""]
        rows.append((order, [name, config, raw, ours, peer] + tilt))
    rows = [r for _, r in sorted(rows, key=lambda r: r[0])]
    table(["log", "config", "RMS of norm at rest - g (m/s^2): raw", "pemcal", "peer",
           "tilt carried: G = I", "pemcal", "peer"], rows)


def whole_process(_):
    """Median wall time of 5 whole processes (scripts/time_process.sh) on 1 and 2 threads."""
    def timed(args):
        out = run(["scripts/time_process.sh", "-n", "5", "--"] + args)
        m = re.search(r"median wall ([0-9.]+) s, median CPU [0-9.]+ s, max RSS ([0-9.]+) MiB", out)
        if not m:
            sys.exit("whole_process: no timing in %r" % out)
        return float(m.group(1)), m.group(2)

    def shown(seconds):
        return "%.3f s" % seconds if seconds >= 0.1 else "%.0f ms" % (1000 * seconds)
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for label, config in [
                ("`calibrate configs/real/xsens.yaml` (51,175 samples; D, b_a, b_g, G free)",
                 "configs/real/xsens.yaml"),
                ("`calibrate configs/accgyro_joint.yaml` (16k samples, 33 parameters)",
                 "configs/accgyro_joint.yaml"),
                ("`calibrate configs/accgyro_sim.yaml` (1,600 samples)", "configs/accgyro_sim.yaml")]:
            args = ["calibrate", config, "--output", os.path.join(work, "result.yaml"), "--threads"]
            one, rss = timed(args + ["1"])
            two, _ = timed(args + ["2"])
            rows.append([label, shown(one), shown(two), "%s MiB" % rss])
    seconds, rss = timed(["list"])
    rows.append(["`pemcal list`", shown(seconds), "", "%s MiB" % rss])
    table(["whole process (median of 5)", "1 thread", "2 threads (default)", "largest resident set"], rows)


def per_sample(_):
    """Library time per sample of the cost and of cost + gradient + Fisher (build/bench/cost_benchmark,
    N = 10^4 samples, the fastest of 3 repetitions)."""
    import json
    out = run([os.path.join(BUILD, "bench", "cost_benchmark"),
               "--benchmark_filter=^BM_(Cost|GradientFisher|GradientFisherTwoThreads)/samples:10000/",
               "--benchmark_repetitions=3", "--benchmark_format=json"])
    best = {}
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        name, params = b["run_name"].split("/")[0], int(re.search(r"params:(\d+)", b["run_name"]).group(1))
        us = b["real_time"] * scale[b["time_unit"]] / 1e4
        best[(name, params)] = min(us, best.get((name, params), us))
    sizes = [12, 15, 21, 33]

    def us(name):
        return ["%.2f us" % best[(name, p)] for p in sizes]

    def ratio(name, target):
        return ["%.2f%s" % (best[(name, p)] / best[(name, 12)], " (%.2f)" % (p / 12.0) if target else "")
                for p in sizes]
    table(["", "12 free (D, b_a)", "15 (+ b_g)", "21 (+ b_g, G)", "33 (+ noise)"], [
        ["cost only (double)"] + us("BM_Cost"),
        ["cost + gradient + Fisher, 1 thread"] + us("BM_GradientFisher"),
        ["cost + gradient + Fisher, 2 threads"] + us("BM_GradientFisherTwoThreads"),
        ["ratio to 12 parameters, 1 thread (target p / 12)"] + ratio("BM_GradientFisher", True),
        ["ratio to 12 parameters, 2 threads"] + ratio("BM_GradientFisherTwoThreads", False)])


def check_simulated(_):
    out = gtest("apps/check_simulated_test", "CheckSimulated.*")
    a05 = need(r"false alarms at level 0.05: (\d+) \(([0-9.]+)\), band \[(\d+), (\d+)\]", out, "check")[0]
    a001 = need(r"false alarms at level 0.001: (\d+) \(([0-9.]+)\), band \[(\d+), (\d+)\]", out,
                "check")[0]
    one = need(r"false alarms at 0.05 with C_new only \(no C_old\): (\d+) \(([0-9.]+)\)", out, "check")[0]
    power = need(r"power at 0.05, b_a shifted by 2 se per entry \((.*?) m/s\^2\): overall (\d+) "
                 r"\(([0-9.]+)\), the block's own test (\d+) \(([0-9.]+)\)", out, "check")[0]
    table(["figure (200 pairs)", "measured", "band / requirement"], [
        ["false alarms at level 0.05", "%s (%s)" % a05[:2], "[%s, %s]" % a05[2:]],
        ["false alarms at level 0.001 (the default)", "%s (%s)" % a001[:2], "at most %s" % a001[3]],
        ["false alarms at 0.05 with `C_new` only, the old estimate taken as exact", "%s (%s)" % one,
         "must leave the band [%s, %s]" % a05[2:]],
        ["power at 0.05, `b_a` shifted by 2 se: overall test (12 dof)", "%s (%s)" % power[1:3],
         "above %s, the band's top" % a05[3]],
        ["power at 0.05, `b_a` shifted by 2 se: the block's own test (3 dof)", "%s (%s)" % power[3:5],
         "above %s" % a05[3]]])


TABLES = {"experiment": experiment, "compare": compare, "recovery": recovery, "joint_ml": joint_ml,
          "identifiability": identifiability, "model_selection": model_selection,
          "sandwich": sandwich, "real_recordings": real_recordings, "xsens": xsens, "mikov": mikov, "bundled_example": bundled_example,
          "whole_process": whole_process, "per_sample": per_sample,
          "imucal": imucal,
          "broad_default": broad_default, "broad_magnetometer": broad_magnetometer,
          "broad_motion": broad_motion,
          "magnetometer_study": magnetometer_study, "robust": robust, "default_config": default_config,
          "check_simulated": check_simulated}


def main():
    if len(sys.argv) < 2 or sys.argv[1] not in TABLES:
        sys.exit(__doc__)
    TABLES[sys.argv[1]](sys.argv[2:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
