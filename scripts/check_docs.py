#!/usr/bin/env python3
"""Checks the links of README.md and docs/*.md (the ctest test docs_links).

For each file: every relative Markdown link target ([text](path), [text](path#anchor),
[text](#anchor)) must exist, and its anchor must be a heading of the target Markdown file; every
path into the repository cited in inline code (`configs/accgyro.yaml`, `scripts/setup.sh`,
`docs/theory.md`, also inside a command line) must exist. A cited path is a token whose first
component is a top-level entry of the repository; paths under results/ and build/ (made by
running), URLs, placeholders (FILE, CONFIG.yaml, my.yaml, <name>, ...) are skipped, and a glob
(`configs/real/*.yaml`) must match something. Fenced code blocks are not read.

Measured tables: in docs/*.md (outside fenced code) every `<!-- table: NAME; command: COMMAND -->` marker (see
scripts/regenerate_docs.py) must be closed by `<!-- end table -->` and name a program that exists:
the first word of COMMAND after any VAR=value (after python3 or bash, the script it runs), and every
scripts/ path in it; build/pemcal stands for apps/pemcal/, build/bench/NAME for bench/NAME.cc and
build/tests/DIR/NAME for tests/DIR/NAME.cc. README.md carries no measured figure: no table marker,
and no table row with a number followed by a unit of time or memory (ns, us, ms, s, min, KiB, MiB,
GiB) or a speed-up ("2.5x", "x faster").

Prints each missing target as FILE:LINE: ... and exits 1 if there is any.

    python3 scripts/check_docs.py [REPO_ROOT]
"""
import glob
import os
import re
import sys

from doc_markers import table_markers, unfenced

ROOT = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                       os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

# Made by running, not in the repository.
GENERATED = ("results", "build")
# Names that stand for the reader's own files.
PLACEHOLDERS = {"my.yaml", "phone.csv", "result.yaml", "report.html", "calibrated.csv",
                "imu.yaml", "log.csv", "exp.yaml", "crash.bin"}
PLACEHOLDER_STEMS = {"FILE", "CONFIG", "RESULT", "LOG", "CAL", "ATT", "S", "PREFIX", "REPORT",
                     "TRUTH", "DIR", "ARGS", "COMMAND", "TOPIC", "OLD"}

LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
CODE = re.compile(r"(`+)(.+?)\1")


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = heading.strip().lower()
    text = re.sub(r"`", "", text)
    text = "".join(c for c in text if c.isalnum() or c in " -_")
    return text.replace(" ", "-")


_anchors = {}


def unfenced_lines(path):
    """(line number, line) of each line of a Markdown file outside its fenced code blocks."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for i, line in unfenced(lines):
        yield i + 1, line


def anchors(path):
    """The anchors of a Markdown file's headings (duplicates numbered as GitHub does)."""
    if path not in _anchors:
        seen = {}
        out = set()
        for _, line in unfenced_lines(path):
            m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if not m:
                continue
            s = slug(m.group(2))
            n = seen.get(s, 0)
            seen[s] = n + 1
            out.add(s if n == 0 else "%s-%d" % (s, n))
        _anchors[path] = out
    return _anchors[path]


def top_level_entries():
    names = set()
    for name in os.listdir(ROOT):
        if name in (".git",) or name.startswith("build") or name in GENERATED:
            continue
        names.add(name)
    return names


def is_placeholder(component):
    if component in PLACEHOLDERS:
        return True
    if any(mark in component for mark in ("<", ">", "...", "\u2026", "NAME", "{", "}", "$")):
        return True
    # FILE, CONFIG.yaml, RESULT.yaml, PREFIX.csv, ...
    return component.split(".")[0].split("_")[0] in PLACEHOLDER_STEMS


def check_cited_path(token, tops):
    """None if fine or not a repository path, else the reason it is missing."""
    token = token.strip("\"'(),;:[]")
    token = token.split("#", 1)[0]
    if "/" not in token or "://" in token:
        return None
    if token.startswith("./"):
        token = token[2:]
    parts = [p for p in token.split("/") if p]
    if not parts or parts[0] not in tops or parts[0] in GENERATED:
        return None
    if any(is_placeholder(p) for p in parts):
        return None
    full = os.path.join(ROOT, *parts)
    if any(c in token for c in "*?"):
        return None if glob.glob(full) else "no file matches"
    return None if os.path.exists(full) else "does not exist"


def check_link(target, md_path):
    if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:
        return None
    path, _, anchor = target.partition("#")
    if path:
        full = os.path.normpath(os.path.join(os.path.dirname(md_path), path))
        rel = os.path.relpath(full, ROOT).split(os.sep)
        if rel[0] in GENERATED:
            return None
        if not os.path.exists(full):
            return "does not exist"
    else:
        full = md_path
    if anchor and full.endswith(".md") and os.path.isfile(full):
        if anchor.lower() not in anchors(full):
            return "no heading with the anchor #" + anchor
    return None


def check_file(md_path, tops):
    problems = []
    shown = os.path.relpath(md_path, ROOT)
    for number, line in unfenced_lines(md_path):
        for m in LINK.finditer(line):
            why = check_link(m.group(1), md_path)
            if why:
                problems.append("%s:%d: link %s: %s" % (shown, number, m.group(1), why))
        for m in CODE.finditer(line):
            for token in m.group(2).split():
                why = check_cited_path(token, tops)
                if why:
                    problems.append("%s:%d: path %s: %s" % (shown, number, token, why))
    return problems


MEASURED = re.compile(r"\d\s*(ns|us|ms|s|min|KiB|MiB|GiB)\b|\d(\.\d+)?x\b|x faster")


def program_path(word):
    """The repository path that a command's program stands for."""
    parts = word.split("/")
    if parts[0] != "build":
        return word
    if parts[1:] == ["pemcal"]:
        return "apps/pemcal"
    if len(parts) == 3 and parts[1] == "bench":
        return "bench/%s.cc" % parts[2]
    if len(parts) == 4 and parts[1] == "tests":
        return "tests/%s/%s.cc" % (parts[2], parts[3])
    return word


def marker_programs(command):
    """The programs a table marker's command runs: its first word (after an interpreter and
    VAR=value settings) and every scripts/ path among its arguments."""
    words = [w for w in command.split() if not re.match(r"^[A-Z_]+=", w)]
    if words and words[0] in ("python3", "bash", "sh") and len(words) > 1:
        words = words[1:]
    return ([words[0]] if words else []) + [w for w in words[1:] if w.startswith("scripts/")]


def check_table_markers(md_path):
    """Every measured-table marker is closed and names a program of the repository."""
    shown = os.path.relpath(md_path, ROOT)
    with open(md_path, encoding="utf-8") as f:
        found, problems = table_markers(f.read().split("\n"))
    problems = ["%s:%s" % (shown, p) for p in problems]
    for name, command, _, at, _ in found:
        for word in marker_programs(command):
            if not os.path.exists(os.path.join(ROOT, program_path(word))):
                problems.append("%s:%d: table %s: program %s does not exist" %
                                (shown, at + 1, name, word))
    return problems


def check_readme_has_no_figures(md_path):
    """README.md: no table marker, no measured figure (a time, a size, a speed-up) in a table."""
    problems = []
    for number, line in unfenced_lines(md_path):
        if line.startswith("<!-- table") or line.startswith("<!-- end table"):
            problems.append("README.md:%d: a measured table belongs in docs/" % number)
        elif line.startswith("|"):
            m = MEASURED.search(CODE.sub("", line))
            if m:
                problems.append("README.md:%d: measured figure %r in a table: it belongs in docs/"
                                % (number, m.group(0)))
    return problems


def main():
    tops = top_level_entries()
    files = [os.path.join(ROOT, "README.md")]
    files += sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
    problems = []
    for md in files:
        if os.path.exists(md):
            problems += check_file(md, tops)
            if os.path.basename(md) == "README.md":
                problems += check_readme_has_no_figures(md)
            else:
                problems += check_table_markers(md)
        else:
            problems.append("%s: missing" % os.path.relpath(md, ROOT))
    for p in problems:
        print(p)
    if problems:
        print("%d broken link(s) or path(s) in the documentation" % len(problems))
        return 1
    print("documentation links: %d files, every link and cited path exists; every measured table "
          "names an existing program; README.md has no measured figure" % len(files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
