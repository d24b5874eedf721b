#!/usr/bin/env python3
"""Checks the links of README.md and docs/*.md (the ctest test docs_links).

For each file: every relative Markdown link target ([text](path), [text](path#anchor),
[text](#anchor)) must exist, and its anchor must be a heading of the target Markdown file; every
path into the repository cited in inline code (`configs/accgyro.yaml`, `scripts/setup.sh`,
`docs/theory.md`, also inside a command line) must exist. A cited path is a token whose first
component is a top-level entry of the repository; paths under results/ and build/ (made by
running), URLs, placeholders (FILE, CONFIG.yaml, my.yaml, <name>, ...) are skipped, and a glob
(`configs/real/*.yaml`) must match something. Fenced code blocks are not read.

Prints each missing target as FILE:LINE: ... and exits 1 if there is any.

    python3 scripts/check_docs.py [REPO_ROOT]
"""
import glob
import os
import re
import sys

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
FENCE = re.compile(r"^\s*(```|~~~)")


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = heading.strip().lower()
    text = re.sub(r"`", "", text)
    text = "".join(c for c in text if c.isalnum() or c in " -_")
    return text.replace(" ", "-")


_anchors = {}


def anchors(path):
    """The anchors of a Markdown file's headings (duplicates numbered as GitHub does)."""
    if path not in _anchors:
        seen = {}
        out = set()
        in_fence = False
        with open(path, encoding="utf-8") as f:
            for line in f:
                if FENCE.match(line):
                    in_fence = not in_fence
                    continue
                m = None if in_fence else re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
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
    in_fence = False
    with open(md_path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if FENCE.match(line):
                in_fence = not in_fence
                continue
            if in_fence:
                continue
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


def main():
    tops = top_level_entries()
    files = [os.path.join(ROOT, "README.md")]
    files += sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))
    problems = []
    for md in files:
        if os.path.exists(md):
            problems += check_file(md, tops)
        else:
            problems.append("%s: missing" % os.path.relpath(md, ROOT))
    for p in problems:
        print(p)
    if problems:
        print("%d broken link(s) or path(s) in the documentation" % len(problems))
        return 1
    print("documentation links: %d files, every link and cited path exists" % len(files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
