"""Helpers of scripts/doc_tables.py: run a program of the release build, print a Markdown table."""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.join(ROOT, "build")


def run(argv, env=None, may_fail=False):
    """Standard output of a command run from the repository root; exits on failure unless
    may_fail, which only warns on standard error."""
    full_env = dict(os.environ)
    full_env.update(env or {})
    p = subprocess.run(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True, env=full_env)
    if p.returncode != 0 and not may_fail:
        sys.exit("%s: exit %d\n%s%s" % (" ".join(argv), p.returncode, p.stdout[-2000:], p.stderr[-2000:]))
    if p.returncode != 0:
        failed = re.findall(r"^\[  FAILED  \] (\S+\.\S+)$", p.stdout, re.M)
        sys.stderr.write("warning: %s: exit %d (failed: %s); the table holds what it printed\n" %
                         (" ".join(argv), p.returncode, ", ".join(sorted(set(failed))) or "?"))
    return p.stdout


def gtest(binary, filter_, env=None):
    """The output of a test binary's tests. A failed assertion does not stop the table (its
    figures are printed all the same) but is reported on standard error, and gtest's failure
    messages are cut out of the printed lines they interrupt."""
    out = run([os.path.join(BUILD, "tests", binary), "--gtest_filter=" + filter_], env, may_fail=True)
    return re.sub(r"[\w./-]*\.cc:\d+: Failure\n(?:.*\n)*?(?=( \| |\[ ))", "", out)


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    print("\n".join(out))


def need(pattern, text, what):
    found = re.findall(pattern, text, re.M)
    if not found:
        sys.exit("%s: no line matches %r in the test's output" % (what, pattern))
    return found


SHORT_BLOCKS = {"accelerometer.gain_misalignment": "D", "accelerometer.bias": "b_a",
                "gyroscope.bias": "b_g", "initial_tilt": "tilt", "accelerometer.lever_arm": "r",
                "gyroscope.gain_misalignment": "G", "accelerometer.motion_noise_log_sd": "s_m"}
