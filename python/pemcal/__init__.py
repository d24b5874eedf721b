"""pemcal from Python: calibrate, apply, simulate and load logs.

The functions run the same code as the `pemcal` program and take the same
files; a config or a result may also be a dict (the YAML's names), and a log
a dict of numpy arrays:

    log = {"t": (N,), "acc": (N, 3), "gyro": (N, 3)[, "mag": (N, 3)]}

in the units the config's `data.units` names (m/s^2 and rad/s by default).
Results come back as dicts with the names of the result YAML (README,
"Files"); matrices are lists of rows. Errors raise pemcal.Error (a
ValueError) with the program's message, which names the file, line, column
or key. Build: the module is built by CMake when Debian's pybind11-dev is
installed; put build/python on PYTHONPATH.
"""

import json
import os
import re
import tempfile

import numpy as np

from . import _pemcal

Error = _pemcal.Error

__all__ = ["Error", "calibrate", "apply", "simulate", "load_log"]

# Keys of a config that hold paths, relative to the config file's folder in a
# file; a dict config's relative paths are relative to the working directory.
_PATH_KEYS = (("data", "path"), ("output", "path"), ("output", "calibrated_csv"))


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} cannot be written to a config")


def _dict_text(mapping, absolute_paths):
    """A dict as YAML text (JSON is YAML), its relative paths made absolute."""
    if absolute_paths:
        mapping = json.loads(json.dumps(mapping, default=_json_default))
        for section, key in _PATH_KEYS:
            values = mapping.get(section)
            if isinstance(values, dict) and isinstance(values.get(key), str):
                values[key] = os.path.abspath(values[key])  # unchanged when absolute
    return json.dumps(mapping, default=_json_default)


def _write_dict(mapping, folder, name, absolute_paths):
    """A dict as a YAML file in `folder`; returns its path."""
    path = os.path.join(folder, name)
    with open(path, "w", encoding="utf-8") as f:
        f.write(_dict_text(mapping, absolute_paths))
    return path


# How the program names a place in a dict config given as text named
# "config": "config[:LINE:COLUMN][: [unknown ]key 'a.b[0].c']". The line and
# column are those of the JSON text, which the caller never saw.
_CONFIG_KEY = re.compile(r"(?m)(?:^|(?<=\s))config(?::\d+:\d+)?: (unknown |duplicated )?key '([^']*)'")
_CONFIG_MARK = re.compile(r"(?m)(?:^|(?<=\s))config:\d+:\d+")


def _subscripts(key):
    """'a.b[0].c' -> "['a']['b'][0]['c']"."""
    out = ""
    for part in key.split("."):
        name, _, rest = part.partition("[")
        out += f"[{name!r}]" + ("[" + rest if rest else "")
    return out


def _dict_message(message, log_path=None):
    """The program's message with places in the dict config named by their
    keys (config['data']['units']['time']) and the temporary CSV of an array
    log named as the arrays' row (log[i])."""
    def where(m):
        kind, key = m.group(1), m.group(2)
        return "config" + _subscripts(key) + (f": {kind}key" if kind else "")
    message = _CONFIG_MARK.sub("config", _CONFIG_KEY.sub(where, message))
    if log_path:
        # Line 1 of the CSV is its header: line n holds row n - 2.
        message = re.sub(re.escape(log_path) + r":(\d+)(?::\d+)?",
                         lambda m: "log" if int(m.group(1)) < 2 else f"log[{int(m.group(1)) - 2}]",
                         message)
        message = message.replace(log_path, "log")
    return message.replace("or with --data FILE", "or with calibrate(..., log=...)")


def _write_log(log, folder):
    """A dict of arrays as a plain CSV log (17 significant digits)."""
    try:
        t = np.asarray(log["t"], dtype=float).reshape(-1)
        acc = np.asarray(log["acc"], dtype=float)
        gyro = np.asarray(log["gyro"], dtype=float)
    except KeyError as e:
        raise Error(f"log: missing array {e.args[0]!r}; expected 't', 'acc', 'gyro' (and optionally 'mag')") from None
    columns = [t[:, None], acc, gyro]
    header = "t,ax,ay,az,gx,gy,gz"
    if "mag" in log:
        columns.append(np.asarray(log["mag"], dtype=float))
        header += ",mx,my,mz"
    for name, a in zip(("acc", "gyro", "mag"), columns[1:]):
        if a.ndim != 2 or a.shape != (t.size, 3):
            raise Error(f"log: array {name!r} has shape {a.shape}; expected ({t.size}, 3), one row per sample of 't'")
    path = os.path.join(folder, "log.csv")
    np.savetxt(path, np.hstack(columns), fmt="%.17g", delimiter=",", header=header, comments="")
    return path


def calibrate(config, log=None, threads=None, verbose=False):
    """Calibrates as `pemcal calibrate` does and returns the result as a dict.

    config: a config file's path, or a dict with the same sections.
    log: None (the config's data.path), a log file's path, or a dict of
        arrays (see the module's documentation).
    threads: overrides optimizer.threads (default: one per core).
    verbose: print the iteration log (the program's stderr) to stderr.

    The config's outputs (output.path, output.calibrated_csv, ...) are
    written as the program writes them; a dict config may leave out
    output.path, and then no file is written at all. Errors in a dict config
    name the key: config['data']['units']['time']: .... The result's
    `status` says whether the fit converged; a fit with no usable estimate
    raises Error.
    """
    config_text = None
    if isinstance(config, dict):
        config_text = _dict_text(config, absolute_paths=True)
        config_path = "config"  # names the dict in messages
    else:
        config_path = os.fspath(config)
    data_path = None
    with tempfile.TemporaryDirectory(prefix="pemcal_") as folder:
        if isinstance(log, dict):
            data_path = _write_log(log, folder)
        elif log is not None:
            data_path = os.fspath(log)
        try:
            out = _pemcal.calibrate(config_path, data_path, None, threads, config_text=config_text,
                                    require_output_path=config_text is None,
                                    log_from_arrays=isinstance(log, dict))
        except Error as e:
            if config_text is None and not isinstance(log, dict):
                raise
            raise Error(_dict_message(str(e), data_path if isinstance(log, dict) else None)) from None
    if verbose:
        import sys
        sys.stderr.write(out["log"])
    return out["result"]


def apply(result, log):
    """Calibrated samples, as `pemcal apply` writes them, as a dict of arrays.

    result: a result file's path or a result dict (as calibrate returns).
    log: a log file's path, read with the units and columns the calibration
        used (the result's data_format), or a dict of arrays in those units.
    Returns SI: t in s, m/s^2, rad/s.
    """
    with tempfile.TemporaryDirectory(prefix="pemcal_") as folder:
        result_path = (_write_dict(result, folder, "result.yaml", absolute_paths=False)
                       if isinstance(result, dict) else os.fspath(result))
        data_path = _write_log(log, folder) if isinstance(log, dict) else os.fspath(log)
        return _pemcal.apply(result_path, data_path, log_from_arrays=isinstance(log, dict))


def simulate(config, seed=None):
    """A simulated log and its truth, as `pemcal simulate` writes them.

    config: a config file's path or a dict (model and simulation sections).
    Returns (log, truth): a dict of arrays and the truth file as a dict.
    """
    with tempfile.TemporaryDirectory(prefix="pemcal_") as folder:
        config_path = (_write_dict(config, folder, "config.yaml", absolute_paths=True)
                       if isinstance(config, dict) else os.fspath(config))
        return _pemcal.simulate(config_path, os.path.join(folder, "sim.csv"),
                                os.path.join(folder, "truth.yaml"), seed)


def load_log(path):
    """A log file (plain CSV or EuRoC) as a dict of arrays, in SI units."""
    return _pemcal.load_log(os.fspath(path))
