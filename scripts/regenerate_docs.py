#!/usr/bin/env python3
"""Regenerates every measured table of docs/*.md from the command that prints it.

A measured table is enclosed in two HTML comments:

    <!-- table: NAME; command: COMMAND [; select: N] -->
    | ... the table ... |
    <!-- end table -->

COMMAND runs in bash from the repository root (the release build in build/); its standard output
must hold the table as Markdown lines starting with `|`. Markers inside fenced code are not read. With `select: N` the N-th table of the
output (1-based) is taken, else the first. A command shared by several tables runs once. The text
between the markers is replaced by the selected table; prose outside the markers is left alone.

    python3 scripts/regenerate_docs.py [--check] [--only NAME ...] [--list] [FILE.md ...]

Prints for every table whether it changed and the time its command took. --check writes nothing
and exits 1 when a table would change (or a command fails); --only regenerates the named tables;
--list prints the markers. Without files, reads docs/*.md. scripts/check_docs.py checks that every
marker's program exists. The figures are those of the build in build/: a warning names the sources
of the library and programs that differ from the last commit at the start or the end of the run.
"""
import argparse
import glob
import os
import subprocess
import sys
import time

from doc_markers import table_markers

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def markers(path):
    """(lines, [[name, command, select, first line index, closing line index], ...]) of a file;
    exits on a malformed marker."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    found, problems = table_markers(lines)
    if problems:
        raise SystemExit("%s:%s" % (path, problems[0]))
    return lines, found


def tables(text):
    """The Markdown tables of a command's output, each a list of lines."""
    out, current = [], []
    for line in text.split("\n"):
        if line.startswith("|"):
            current.append(line.rstrip())
        elif current:
            out.append(current)
            current = []
    if current:
        out.append(current)
    return out


def run(command, cache):
    """(stdout, seconds, error) of a command, run once per distinct command."""
    if command not in cache:
        start = time.time()
        p = subprocess.run(["bash", "-c", command], cwd=ROOT, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, universal_newlines=True)
        error = None if p.returncode == 0 else "exit %d: %s" % (p.returncode, p.stderr.strip()[-400:])
        for line in p.stderr.split("\n"):
            if line.startswith("warning:"):
                print("  " + line, flush=True)
        cache[command] = (p.stdout, time.time() - start, error)
        return cache[command]
    stdout, _, error = cache[command]
    return stdout, 0.0, error


SOURCES = ("framework", "models", "optimizers", "apps", "bench")


def modified_sources():
    """The library and program sources that differ from the last commit (git status)."""
    p = subprocess.run(["git", "status", "--porcelain", "--"] + list(SOURCES), cwd=ROOT,
                       stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, universal_newlines=True)
    return sorted(line[3:] for line in p.stdout.split("\n") if line.strip())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 if a table changes")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="only these tables")
    ap.add_argument("--list", action="store_true", help="print the markers and exit")
    args = ap.parse_args()
    files = args.files or sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
    cache = {}
    changed = failed = 0
    names = set()
    total = time.time()
    dirty_at_start = modified_sources()
    for path in files:
        _, found = markers(path)
        shown = os.path.relpath(path, ROOT)
        new_tables = {}
        for name, command, select, begin, end in found:
            if name in names:
                raise SystemExit("%s: table name %s used twice" % (shown, name))
            names.add(name)
            if args.list:
                print("%s %s: %s%s" % (shown, name, command, "" if select == 1 else " (table %d)" % select))
                continue
            if args.only and name not in args.only:
                continue
            stdout, seconds, error = run(command, cache)
            got = tables(stdout)
            if error is None and len(got) < select:
                error = "printed %d table(s), table %d wanted" % (len(got), select)
            if error:
                failed += 1
                print("%s %s: FAILED after %.1f s (%s)" % (shown, name, seconds, error), flush=True)
                continue
            new_tables[name] = (got[select - 1], seconds)
        if not new_tables:
            continue
        # Read the file again: a long command may have run while its prose was edited.
        lines, found = markers(path)
        report = []
        for name, _, _, begin, end in reversed(found):
            if name not in new_tables:
                continue
            new, seconds = new_tables[name]
            if lines[begin + 1:end] == new:
                report.append("%s %s: unchanged (%.1f s)" % (shown, name, seconds))
                continue
            changed += 1
            report.append("%s %s: %s (%.1f s)" % (shown, name, "would change" if args.check else "changed",
                                                  seconds))
            lines[begin + 1:end] = new
        print("\n".join(reversed(report)), flush=True)
        if not args.check:
            with open(path, "w", encoding="utf-8") as f:
                f.write("\n".join(lines))
    if not args.list:
        dirty = sorted(set(dirty_at_start) | set(modified_sources()))
        if dirty:
            print("warning: the figures come from a build of a tree with uncommitted changes: " +
                  ", ".join(dirty))
    if args.only:
        for name in set(args.only) - names:
            print("no table named %s" % name)
            failed += 1
    if not args.list:
        print("%d table(s) run, %d changed, %d failed, %.1f s in all" %
              (len(names if not args.only else set(args.only) & names), changed, failed,
               time.time() - total))
    return 1 if failed or (args.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main())
