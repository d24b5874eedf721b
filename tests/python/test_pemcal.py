"""The Python module against the program's own behaviour: a simulated log is
calibrated to within a few standard errors of its truth, from a file config
and from a dict config with the log as arrays (the same estimate both ways),
apply() is D^-1 (y - b), and bad input raises pemcal.Error with the key or
file named, as the program's messages do (for a dict config: its keys, not
a temporary file). A dict config without output.path writes no file."""

import os
import tempfile

import numpy as np
import pytest

import pemcal

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

SIM_CONFIG = {
    "data": {"path": "unused.csv"},
    "model": {"name": "accgyro", "gravity": 9.81},
    "simulation": {
        "seed": 4,
        "initial_orientation_deg": [10, -20, 0],
        "truth": {"accelerometer": {
            "gain_misalignment": [[1.03, 0.01, -0.02], [0.0, 0.97, 0.03], [0.01, 0.0, 1.01]],
            "bias": [0.1, -0.2, 0.15]}},
    },
    "optimizer": {"name": "gauss_newton"},
}


@pytest.fixture(scope="module")
def simulated():
    return pemcal.simulate(SIM_CONFIG, seed=4)


def test_simulate_returns_arrays_and_truth(simulated):
    log, truth = simulated
    n = log["t"].shape[0]
    assert n == 1600  # the default profile at 100 Hz
    assert log["acc"].shape == (n, 3) and log["gyro"].shape == (n, 3)
    assert truth["parameters"]["accelerometer"]["bias"] == [0.1, -0.2, 0.15]


def test_calibrate_dict_config_and_array_log_recover_the_truth(simulated, tmp_path):
    log, truth = simulated
    config = dict(SIM_CONFIG, output={"path": str(tmp_path / "result.yaml")})
    result = pemcal.calibrate(config, log=log, threads=1)
    assert result["status"] == "converged"
    assert result["samples"] == 1600
    D = np.array(result["parameters"]["accelerometer"]["gain_misalignment"])
    se = np.array(result["standard_errors"]["accelerometer"]["gain_misalignment"])
    D_true = np.array(truth["parameters"]["accelerometer"]["gain_misalignment"])
    assert np.all(np.abs(D - D_true) < 5 * se)  # every entry within 5 standard errors
    # The same log from a file and the same config from a file: the same estimate.
    csv = tmp_path / "sim.csv"
    np.savetxt(csv, np.column_stack([log["t"], log["acc"], log["gyro"]]), fmt="%.17g",
               delimiter=",", header="t,ax,ay,az,gx,gy,gz", comments="")
    cfg = tmp_path / "exp.yaml"
    cfg.write_text("data:\n  path: sim.csv\nmodel:\n  name: accgyro\n  gravity: 9.81\n"
                   "optimizer:\n  name: gauss_newton\noutput:\n  path: result2.yaml\n")
    again = pemcal.calibrate(str(cfg), threads=2)
    assert again["parameters"] == result["parameters"]
    assert os.path.exists(tmp_path / "result2.yaml")  # the config's output, as the program writes it


def test_apply_is_the_inverse_affine_map(simulated, tmp_path):
    log, _ = simulated
    config = dict(SIM_CONFIG, output={"path": str(tmp_path / "result.yaml")})
    result = pemcal.calibrate(config, log=log)
    cal = pemcal.apply(result, log)
    D = np.array(result["parameters"]["accelerometer"]["gain_misalignment"])
    b = np.array(result["parameters"]["accelerometer"]["bias"])
    expected = np.linalg.solve(D, (log["acc"] - b).T).T
    np.testing.assert_allclose(cal["acc"], expected, rtol=1e-12, atol=1e-12)
    # The result file gives the same samples as the dict.
    from_file = pemcal.apply(str(tmp_path / "result.yaml"), log)
    np.testing.assert_allclose(from_file["acc"], cal["acc"], rtol=1e-15, atol=0)


def test_load_log_reads_the_bundled_example():
    log = pemcal.load_log(os.path.join(ROOT, "data", "mikoff_mpu9150", "imu0.csv"))
    assert log["acc"].shape[1] == 3 and log["acc"].shape[0] == log["t"].shape[0] > 10000
    assert abs(np.median(np.linalg.norm(log["acc"], axis=1)) - 9.8) < 0.5  # m/s^2


def test_errors_raise_pemcal_error_with_the_program_message(tmp_path):
    bad = dict(SIM_CONFIG, model={"name": "accgyro", "gravty": 9.81})  # a typo
    with pytest.raises(pemcal.Error, match="gravty"):
        pemcal.calibrate(bad, log={"t": [0.0, 0.01], "acc": [[0, 0, 9.8]] * 2, "gyro": [[0, 0, 0]] * 2})
    with pytest.raises(pemcal.Error, match="no_such_file.csv"):
        pemcal.load_log(str(tmp_path / "no_such_file.csv"))
    with pytest.raises(pemcal.Error, match="'gyro'"):
        pemcal.apply({"pemcal_result": 1}, {"t": [0.0], "acc": [[0, 0, 9.8]]})
    assert issubclass(pemcal.Error, ValueError)


def test_dict_config_without_output_path_returns_the_result_and_writes_no_file(
        simulated, tmp_path, monkeypatch):
    log, _ = simulated
    work, temp = tmp_path / "work", tmp_path / "temp"
    work.mkdir()
    temp.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("TMPDIR", str(temp))
    monkeypatch.setattr(tempfile, "tempdir", str(temp))  # the folder Python's tempfile uses
    config = {k: v for k, v in SIM_CONFIG.items() if k != "data"}  # no output, no data.path
    result = pemcal.calibrate(config, log=log, threads=1)
    assert result["status"] == "converged"
    assert result["samples"] == 1600
    assert np.array(result["parameters"]["accelerometer"]["gain_misalignment"]).shape == (3, 3)
    assert os.listdir(work) == []
    assert os.listdir(temp) == []
    # The other outputs of a dict config are written as the program writes them.
    config["output"] = {"calibrated_csv": "cal.csv"}  # relative: to the working folder
    pemcal.calibrate(config, log=log, threads=1)
    assert os.listdir(work) == ["cal.csv"]
    assert pemcal.load_log(str(work / "cal.csv"))["t"].shape == (1600,)
    assert os.listdir(temp) == []


def test_dict_config_errors_name_the_key_not_a_temporary_file(simulated):
    log, _ = simulated
    temp = tempfile.gettempdir()
    bad = dict(SIM_CONFIG, data={"units": {"time": "minutes"}})
    with pytest.raises(pemcal.Error) as e:
        pemcal.calibrate(bad, log=log)
    message = str(e.value)
    assert "config['data']['units']['time']: " in message
    assert "minutes" in message
    assert temp not in message and "pemcal_" not in message and "--output" not in message
    typo = dict(SIM_CONFIG, model={"name": "accgyro", "gravty": 9.81})
    with pytest.raises(pemcal.Error, match=r"config\['model'\]\['gravty'\]: unknown key"):
        pemcal.calibrate(typo, log=log)
    no_log = {k: v for k, v in SIM_CONFIG.items() if k != "data"}
    with pytest.raises(pemcal.Error, match=r"config\['data'\]\['path'\]: missing") as e:
        pemcal.calibrate(no_log)
    assert "--data" not in str(e.value)
    # A bad log of arrays is named as the arrays' row, not the CSV they pass through.
    backwards = dict(log, t=log["t"].copy())
    backwards["t"][10] = backwards["t"][5]
    with pytest.raises(pemcal.Error) as e:
        pemcal.calibrate(dict(SIM_CONFIG), log=backwards)
    assert temp not in str(e.value) and "log.csv" not in str(e.value), str(e.value)
    assert "log[10]" in str(e.value), str(e.value)


def test_arrays_in_the_configured_units_calibrate_and_apply_as_si(simulated):
    """Arrays in g, deg/s and ms with data.units saying so (and a column map
    for the logger's file, which arrays do not need): the estimate is the SI
    one, and apply() returns SI samples, as `pemcal apply` does."""
    log, _ = simulated
    si = pemcal.calibrate(SIM_CONFIG, log=log, threads=1)
    g, deg = 9.80665, np.pi / 180.0
    scaled = {"t": log["t"] * 1e3, "acc": log["acc"] / g, "gyro": log["gyro"] / deg}
    config = dict(SIM_CONFIG, data={
        "path": "unused.csv",
        "units": {"accelerometer": "g", "gyroscope": "deg/s", "time": "ms"},
        "columns": {"t": "timestamp_ms", "ax": "acc_x_g", "ay": "acc_y_g", "az": "acc_z_g",
                    "gx": "gyr_x_dps", "gy": "gyr_y_dps", "gz": "gyr_z_dps"}})
    result = pemcal.calibrate(config, log=scaled, threads=1)
    assert result["data_format"]["units"]["accelerometer"] == "g"
    D = np.array(result["parameters"]["accelerometer"]["gain_misalignment"])
    D_si = np.array(si["parameters"]["accelerometer"]["gain_misalignment"])
    se = np.array(si["standard_errors"]["accelerometer"]["gain_misalignment"])
    # The unit conversions round at the last bits only: far below the noise.
    assert np.all(np.abs(D - D_si) <= 1e-6 * (1 + se))
    cal = pemcal.apply(result, scaled)
    cal_si = pemcal.apply(si, log)
    np.testing.assert_allclose(cal["t"], log["t"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cal["acc"], cal_si["acc"], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(cal["gyro"], cal_si["gyro"], rtol=1e-5, atol=1e-7)
