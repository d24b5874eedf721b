"""The measured-table markers of the documentation (docs/development.md, "Regenerating the
figures"), read one way for scripts/regenerate_docs.py, which rewrites the tables, and for
scripts/check_docs.py, which checks the markers:

    <!-- table: NAME; command: COMMAND [; select: N] -->
    | ... the table ... |
    <!-- end table -->

Markers inside fenced code blocks are examples and are not read.
"""
import re

FENCE = re.compile(r"^\s*(```|~~~)")
OPEN = re.compile(r"^<!-- table: ([A-Za-z0-9_.-]+); command: (.+?)(?:; select: (\d+))? -->\s*$")
CLOSE = re.compile(r"^<!-- end table -->\s*$")


def unfenced(lines):
    """(index, line) of each line outside the fenced code blocks (the fence lines left out)."""
    in_fence = False
    for i, line in enumerate(lines):
        if FENCE.match(line):
            in_fence = not in_fence
        elif not in_fence:
            yield i, line


def table_markers(lines):
    """The tables of a file's lines and what is wrong with their markers:
    ([[name, command, select, open index, close index], ...], ["LINE: problem", ...]), the
    problems' line numbers 1-based."""
    found, problems = [], []
    open_at = None
    for i, line in unfenced(lines):
        m = OPEN.match(line)
        if m:
            if open_at is not None:
                problems.append("%d: table marker inside the table of line %d" % (i + 1, open_at + 1))
            found.append([m.group(1), m.group(2), int(m.group(3) or 1), i, None])
            open_at = i
        elif CLOSE.match(line):
            if open_at is None:
                problems.append("%d: <!-- end table --> without a marker" % (i + 1))
            else:
                found[-1][4] = i
            open_at = None
        elif line.startswith("<!-- table"):
            problems.append("%d: malformed table marker" % (i + 1))
    if open_at is not None:
        problems.append("%d: table marker without <!-- end table -->" % (open_at + 1))
    return found, problems
