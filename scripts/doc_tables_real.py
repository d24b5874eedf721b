"""The tables of scripts/doc_tables.py that calibrate the bundled real logs with pemcal (results
against the peers' published calibrations, BROAD's trials against the motion capture) and the
magnetometer study of build/bench/magnetometer_benchmark."""
import math
import os
import re
import sys
import tempfile
import time

import yaml  # PyYAML, as the Python tests use

from doc_tables_common import BUILD, ROOT, SHORT_BLOCKS, need, run, table


def calibrate(config, work, name):
    """The result (a dict) of pemcal calibrate CONFIG, written into work/. A poor fit is accepted
    (--accept-poor-fit: exit 0 or 3, not 7): the tables measure the estimate whatever the misfit
    gate says, and show its verdict where it matters."""
    path = os.path.join(work, name + ".yaml")
    run([os.path.join(BUILD, "pemcal"), "calibrate", config, "--output", path, "--accept-poor-fit"])
    with open(path, encoding="utf-8") as f:
        return yaml.safe_load(f)


# Published calibrations, copied from the peers' own tables (data/*/PROVENANCE.md); not measured.
IMU_TK_ACC = "| imu_tk | 1.03615 | 0.00348 | 0.00930 | 1.03003 | 0.02197 | 1.03662 | 0.8905 | 1.2680 | -1.0090 |"
IMU_TK_GYRO = ("| imu_tk | 0.95567 | 0.95302 | 0.95490 | -0.00568 | -0.00137 | -0.00900 | 0.05105 | "
               "-0.02419 | 0.00258 | 0.00182 | -0.06164 | -0.05124 |")
MIKOV_ACC = ["0.363 | 0.315 | 0.647 | 0.123 | 0.02 | 0.317 | 0.103 | 0.097 | 0.344",
             "0.471 | 0.482 | 0.932 | -0.284 | -0.01 | 0.145 | 0.09 | 0.07 | 0.338",
             "0.382 | 0.355 | 0.78 | 0.26 | -0.012 | 0.282 | 0.096 | 0.008 | -0.045",
             "0.263 | 0.448 | 0.721 | -0.009 | -0.028 | -0.104 | 0.065 | 0.092 | -0.009",
             "0.251 | 0.286 | 0.804 | 0.056 | 0 | 0.191 | 0.07 | 0.036 | 0.182"]
MIKOV_GYRO = ["0.041 | 0.457 | 0.826 | -0.034 | -0.12 | 0.806 | 1.146 | -0.401 | 1.261 | 0.03 | -0.364 | -0.074",
              "0.007 | 0.26 | -0.179 | -0.639 | 0.21 | 0.262 | -0.573 | 1.089 | 0.286 | -0.565 | 0.013 | 0.069",
              "-0.058 | 0.277 | 0.242 | 0.15 | -0.072 | 0.876 | 0.573 | -0.344 | 1.261 | 0.142 | -0.482 | -0.079",
              "0.227 | 0.599 | 0.308 | -0.105 | 0.025 | 0.072 | -1.261 | 1.031 | 4.813 | -0.102 | -0.129 | 0.015",
              "0.226 | 0.57 | 0.853 | 0.08 | 0.178 | 0.497 | -1.031 | 0.401 | 1.432 | 0.077 | -0.223 | 0.075"]


def xsens(_):
    with tempfile.TemporaryDirectory() as work:
        r = calibrate("configs/real/xsens.yaml", work, "xsens")
    acc, gyro = r["parameters"]["accelerometer"], r["parameters"]["gyroscope"]
    se_acc, se_gyro = r["standard_errors"]["accelerometer"], r["standard_errors"]["gyroscope"]
    upper = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
    gyro_entries = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]

    def row(name, D, b, entries, d_fmt, b_fmt):
        return [name] + [d_fmt % D[i][j] for i, j in entries] + [b_fmt % v for v in b]
    table(["accelerometer", "D_11", "D_12", "D_13", "D_22", "D_23", "D_33", "b_x", "b_y", "b_z (m/s^2)"],
          [row("pemcal", acc["gain_misalignment"], acc["bias"], upper, "%.5f", "%.4f"),
           row("standard error", se_acc["gain_misalignment"], se_acc["bias"], upper, "%.5f", "%.4f")])
    print(IMU_TK_ACC + "\n")
    table(["gyroscope", "G_11", "G_22", "G_33", "G_12", "G_13", "G_21", "G_23", "G_31", "G_32", "b_x",
           "b_y", "b_z (rad/s)"],
          [row("pemcal", gyro["gain_misalignment"], gyro["bias"], gyro_entries, "%.5f", "%.5f"),
           row("standard error", se_gyro["gain_misalignment"], se_gyro["bias"], gyro_entries, "%.5f",
               "%.5f")])
    print(IMU_TK_GYRO)


def mikov(_):
    """Units #1-#5 in the authors' parametrisation (docs/results.md, "Five MPU-9150 units")."""
    deg = math.pi / 180
    configs = ["configs/accgyro_joint.yaml"] + ["configs/real/mpu9150_imu%d.yaml" % u for u in range(1, 5)]
    acc_rows, gyro_rows = [], []
    with tempfile.TemporaryDirectory() as work:
        for u, config in enumerate(configs):
            r = calibrate(config, work, "unit%d" % u)["parameters"]
            D, b = r["accelerometer"]["gain_misalignment"], r["accelerometer"]["bias"]
            G, bg = r["gyroscope"]["gain_misalignment"], r["gyroscope"]["bias"]
            eps = [G[2][1], -G[2][0], G[1][0]]  # G = (I + [eps]x) M_g, first order
            acc = [100 * (D[i][i] - 1) for i in range(3)] + [D[1][2] / deg, D[0][1] / deg, D[0][2] / deg] + b
            gyro = ([100 * (G[i][i] - 1) for i in range(3)] +
                    [(G[1][2] + eps[0]) / deg, (G[0][1] + eps[2]) / deg, (G[0][2] - eps[1]) / deg] +
                    [v / deg for v in bg] + [e / deg for e in eps])
            acc_rows.append(["#%d pemcal" % (u + 1)] + ["%.3f" % v for v in acc])
            acc_rows.append(["#%d Mikov et al." % (u + 1), MIKOV_ACC[u]])
            gyro_rows.append(["#%d pemcal" % (u + 1)] + ["%.3f" % v for v in gyro])
            gyro_rows.append(["#%d Mikov et al." % (u + 1), MIKOV_GYRO[u]])
    table(["accelerometer", "s_x", "s_y", "s_z", "m_yz", "m_xy", "m_xz", "b_x", "b_y", "b_z (m/s^2)"],
          acc_rows)
    print()
    table(["gyroscope", "s_x", "s_y", "s_z", "m_yz", "m_xy", "m_xz", "b_x", "b_y", "b_z (deg/s)", "eps_x",
           "eps_y", "eps_z"], gyro_rows)


BROAD_TRIALS = [("01 slow rotation", "01_undisturbed_slow_rotation_A"),
                ("07 fast rotation", "07_undisturbed_fast_rotation_B"),
                ("33 magnet at 2 cm", "33_disturbed_attached_magnet_2cm")]


def broad_peers():
    """Madgwick's and Mahony's errors per trial, from data/broad/PROVENANCE.md (the dataset's own):
    its first two-column table of trials (VQF's, after it, has the same shape)."""
    with open(os.path.join(ROOT, "data", "broad", "PROVENANCE.md"), encoding="utf-8") as f:
        rows = re.findall(r"^\| (\d\d_\w+) \| ([^|]+) \| ([^|]+) \|$", f.read(), re.M)
    peers = {}
    for r in rows:
        peers.setdefault(r[0], (r[1].strip(), r[2].strip()))
    return peers


def broad_run(config, trial, work, edit=None, may_fail=False):
    """Calibrates one BROAD trial with CONFIG (its outputs moved into work/, EDIT applied to the
    config's dict); returns the result, the wall time (one thread) and the attitude errors
    (total, heading, inclination in degrees) of the filtered and of the smoothed attitude.
    MAY_FAIL: a non-zero exit (e.g. 3, not identifiable) only warns; the result is read."""
    with open(os.path.join(ROOT, config), encoding="utf-8") as f:
        c = yaml.safe_load(f)
    c["data"]["path"] = os.path.join(ROOT, "data", "broad", trial + ".csv")
    out = c.setdefault("output", {})
    for key in ("path", "orientation_csv", "smoothed_orientation_csv"):
        if key in out or key != "smoothed_orientation_csv":
            out[key] = os.path.join(work, key + ".csv" if key != "path" else "result.yaml")
    out.pop("report", None)
    out.pop("calibrated_csv", None)
    if edit:
        edit(c)
    path = os.path.join(work, "config.yaml")
    with open(path, "w", encoding="utf-8") as f:
        yaml.safe_dump(c, f)
    start = time.time()
    # BROAD's fast and disturbed trials are poor fits (their tables' gate column): accepted, as above.
    run([os.path.join(BUILD, "pemcal"), "calibrate", path, "--threads", "1", "--accept-poor-fit"],
        may_fail=may_fail)
    seconds = time.time() - start
    with open(out["path"], encoding="utf-8") as f:
        result = yaml.safe_load(f)
    reference = os.path.join(ROOT, "data", "broad", trial + "_reference.csv")
    errors = []
    for key in ("orientation_csv", "smoothed_orientation_csv"):
        if key in out:
            errors.append(run([sys.executable, "scripts/broad_orientation.py", out[key], reference]).split())
    return result, seconds, errors


def broad_default(_):
    peers = broad_peers()
    rows = []
    for label, trial in BROAD_TRIALS:
        with tempfile.TemporaryDirectory() as work:
            r, seconds, errors = broad_run("configs/real/broad_default.yaml", trial, work)
        d = r["diagnostics"]
        kept = [SHORT_BLOCKS.get(b, b) for b in r["reproduce"]["free_blocks"]]
        madgwick, mahony = peers[trial]
        rows.append([label, ", ".join(b for b in kept if b not in ("D", "b_a")) or "none",
                     "%.3g" % d["mean_nis"], "%s (whiteness %.2f)" % (d["model_fit"]["verdict"],
                                                                    d["max_autocorrelation"]),
                     "%s deg" % errors[0][2], madgwick.split(" / ")[2], mahony.split(" / ")[2],
                     "%s, %.1f s" % (r["status"], seconds)])
    table(["trial", "kept beyond D, b_a", "mean NIS", "gate", "inclination RMSE", "Madgwick",
           "Mahony", "status, whole run (1 thread)"], rows)


def broad_magnetometer(_):
    peers = broad_peers()

    def uncalibrated(c):
        # The nominal calibration (D = I, b_a = 0, D_m = 44.3 uT I, o_m = 0, dip 68 deg to start);
        # only the dip and the magnetometer's noise estimated.
        c["model"]["free"] = ["magnetometer.dip_angle", "magnetometer.noise_log_sd",
                              "magnetometer.noise_cholesky_offdiag"]
        c["model"]["initial"]["magnetometer"] = {
            "gain_misalignment": [[44.3, 0, 0], [0, 44.3, 0], [0, 0, 44.3]], "bias": [0, 0, 0],
            "dip_angle_deg": 68}

    def d_b_a_free(c):
        c["model"]["free"] += ["accelerometer.gain_misalignment", "accelerometer.bias"]
    rows = []
    for label, trial in BROAD_TRIALS:
        with tempfile.TemporaryDirectory() as work:
            r, seconds, (filtered, smoothed) = broad_run("configs/magnetometer.yaml", trial, work)
        variants = []
        for edit in (uncalibrated, d_b_a_free):
            with tempfile.TemporaryDirectory() as work:
                variants.append(" / ".join(broad_run("configs/magnetometer.yaml", trial, work, edit)[2][0]))
        rows.append([label, "%s (%s, %.1f s)" % (" / ".join(filtered), r["status"], seconds),
                     " / ".join(smoothed)] + variants + list(peers[trial]))
    table(["trial", "`configs/magnetometer.yaml` (filtered; status, whole run on 1 thread)", "smoothed",
           "uncalibrated", "D, b_a also free", "Madgwick", "Mahony"], rows)


BROAD_ALL = ["01_undisturbed_slow_rotation_A", "05_undisturbed_slow_rotation_with_breaks_B",
             "07_undisturbed_fast_rotation_B", "10_undisturbed_slow_translation_A",
             "16_undisturbed_fast_translation_B", "21_undisturbed_fast_combined",
             "25_disturbed_tapping_B", "33_disturbed_attached_magnet_2cm"]


def broad_vqf():
    """VQF's real-time errors per trial: the second two-column table of data/broad/PROVENANCE.md."""
    with open(os.path.join(ROOT, "data", "broad", "PROVENANCE.md"), encoding="utf-8") as f:
        rows = re.findall(r"^\| (\d\d_\w+) \| ([^|]+) \| ([^|]+) \|$", f.read(), re.M)
    seen, vqf = set(), {}
    for r in rows:
        if r[0] in seen:
            vqf.setdefault(r[0], r[1].strip())
        seen.add(r[0])
    return vqf


def broad_motion(_):
    """configs/magnetometer.yaml on BROAD's eight trials: as it is, with the body's acceleration as
    filter states (the motion blocks free; the filtered attitude only), and with D, b_a free too."""
    motion = ["motion.acceleration_log_sd", "motion.log_time_constant"]

    def with_motion(extra):
        def edit(c):
            c["model"]["free"] += motion + extra
            c["output"].pop("smoothed_orientation_csv", None)
        return edit
    vqf = broad_vqf()
    rows = []
    for trial in BROAD_ALL:
        cells = [trial[:2]]
        for edit in (None, with_motion([]),
                     with_motion(["accelerometer.gain_misalignment", "accelerometer.bias"])):
            with tempfile.TemporaryDirectory() as work:
                r, seconds, errors = broad_run("configs/magnetometer.yaml", trial, work, edit, True)
            cell = "%s (%s, %s, %.0f s)" % (" / ".join(errors[0]), r["status"],
                                           r["diagnostics"]["model_fit"]["verdict"], seconds)
            m = r["parameters"].get("motion")
            if m:
                cell += "; %.2f, %.2f m/s^2, %.3f s" % (m["acceleration_sd"][0], m["acceleration_sd"][1],
                                                       m["time_constant"])
            cells.append(cell)
        rows.append(cells + [vqf[trial]])
    table(["trial", "`configs/magnetometer.yaml`", "+ motion states; s_h, s_v, tau",
           "+ motion states, D, b_a; s_h, s_v, tau", "VQF real-time"], rows)


def magnetometer_study(args):
    out = run([os.path.join(BUILD, "bench", "magnetometer_benchmark"), "--study"] + args)
    units = {"accelerometer.bias": "m/s^2", "gyroscope.bias": "rad/s", "magnetometer.gain_misalignment": "uT",
             "magnetometer.bias": "uT", "magnetometer.dip_angle": "rad"}
    found = need(r"^(\S+)\s+([-0-9.e+]+)\s+([-0-9.e+]+)\s+([-0-9.e+]+)$", out, "magnetometer_study")
    table(["block", "RMSE", "root-mean Fisher bound", "ratio"],
          [[b, "%s %s" % (rmse, units.get(b, "")), bound, ratio] for b, rmse, bound, ratio in found])
    print()
    print(need(r"^(.*runs \(seeds.*)$", out, "magnetometer_study")[0])
    print(need(r"^(heading error.*)$", out, "magnetometer_study")[0])


def bundled_example(_):
    """MPU-9150 #1 (the bundled example): scales and biases of three fits against Mikov et al."""
    with tempfile.TemporaryDirectory() as work:
        with open(os.path.join(ROOT, "configs", "accgyro.yaml"), encoding="utf-8") as f:
            c = yaml.safe_load(f)
        c["data"]["path"] = os.path.join(ROOT, "data", "mikoff_mpu9150", "imu0.csv")
        c["model"]["free"] = ["accelerometer.gain_misalignment", "accelerometer.bias"]
        c["model"]["motion_accel_sigma"] = 1.0
        c["output"] = {"path": os.path.join(work, "d_b_a.yaml")}
        path = os.path.join(work, "d_b_a_config.yaml")
        with open(path, "w", encoding="utf-8") as f:
            yaml.safe_dump(c, f)
        fits = [calibrate("configs/accgyro.yaml", work, "auto")["parameters"],
                calibrate(path, work, "d_b_a")["parameters"],
                calibrate("configs/accgyro_joint.yaml", work, "joint")["parameters"]]

    def row(label, block, p, to_unit=1.0):
        M, b = p[block]["gain_misalignment"], p[block]["bias"]
        return [label] + ["%.3f %%" % (100 * (M[i][i] - 1)) for i in range(3)] + \
            ["%.3f" % (v / to_unit) for v in b]
    mikov_acc = [v.strip() for v in MIKOV_ACC[0].split("|")]
    mikov_gyro = [v.strip() for v in MIKOV_GYRO[0].split("|")]
    table(["accelerometer", "scale x", "scale y", "scale z", "b_x", "b_y", "b_z (m/s^2)"], [
        row("pemcal `configs/accgyro.yaml` (`free: auto`, the model above), `D_ii - 1`, `b_a`",
            "accelerometer", fits[0]),
        row("pemcal D, b_a only (nuisance from the rests, `motion_accel_sigma: 1`)", "accelerometer",
            fits[1]),
        row("pemcal `configs/accgyro_joint.yaml` (every block jointly)", "accelerometer", fits[2]),
        ["Mikov et al., unit #1"] + ["%s %%" % v for v in mikov_acc[:3]] + mikov_acc[6:9]])
    print()
    deg = math.pi / 180
    table(["gyroscope", "scale x", "scale y", "scale z", "b_x", "b_y", "b_z (deg/s)"], [
        row("pemcal `configs/accgyro.yaml`, `G_ii - 1`, `b_g`", "gyroscope", fits[0], deg),
        row("pemcal `configs/accgyro_joint.yaml`, `G_ii - 1`, `b_g`", "gyroscope", fits[2], deg),
        ["Mikov et al., unit #1"] + ["%s %%" % v for v in mikov_gyro[:3]] + mikov_gyro[6:9]])


def imucal(_):
    """imucal's session: frame-free scales, biases and the gyroscope at rest, against imucal's."""
    out = run([os.path.join(BUILD, "tests", "models", "real_recordings_test"),
               "--gtest_filter=RealRecordings.ImucalFerraris*"])
    three = r"([-0-9.]+) ([-0-9.]+) ([-0-9.]+)"
    found = need(r"scales \|row of D\| - 1: pemcal %s %%, imucal %s %%; b_a pemcal %s, imucal %s m/s\^2; "
                 r"b_g pemcal %s, imucal %s rad/s" % ((three,) * 6), out, "imucal")[0]
    with tempfile.TemporaryDirectory() as work:
        r = calibrate("configs/real/imucal_ferraris.yaml", work, "imucal")
    se = r["standard_errors"]["accelerometer"]
    # The gyroscope at rest is the mean of the first rest: its s.d. is the noise s.d. over sqrt(n).
    n = (r["stationary"]["end_s"] - r["stationary"]["start_s"]) * r["sample_rate_hz"]
    sd_g = [math.sqrt(r["parameters"]["gyroscope"]["noise_covariance"][i][i] / n) for i in range(3)]
    table(["", "scale x", "scale y", "scale z", "b_x", "b_y", "b_z (m/s^2)", "gyroscope at rest x", "y",
           "z (rad/s)"], [
        ["pemcal"] + ["%s %%" % v for v in found[0:3]] + list(found[6:9]) + list(found[12:15]),
        ["standard error (of D_ii; at rest: s.d. of the first rest's mean)"] +
        ["%.3f" % (100 * se["gain_misalignment"][i][i]) for i in range(3)] +
        ["%.4f" % v for v in se["bias"]] + ["%.5f" % v for v in sd_g],
        ["imucal"] + ["%s %%" % v for v in found[3:6]] + list(found[9:12]) + list(found[15:18])])
