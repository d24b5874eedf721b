#!/usr/bin/env python3
"""The HTML report in a real browser (headless Chromium).

Calibrates the bundled example with `--report`, then:
  1. lays the page out in Chromium with a probe script appended to a copy
     (the report itself has none) that records the box of every figure,
     panel and table and the number of drawn SVG elements in each panel;
  2. screenshots the unmodified report at the same width and checks the
     page is not blank and that every panel holds a drawing in colour (a
     figure that failed to render, or rendered its axes only, fails).
Prints the report's size and the render time (README, "The report").

usage: report_browser_test.py PEMCAL_BINARY CHROMIUM
"""
import json
import os
import re
import subprocess
import sys
import tempfile
import time

from PIL import Image

WIDTH = 1240
FIGURES = ["sphere", "norm", "nis", "cost", "correlation", "eigenvalues"]
TABLES = ["summary", "selection", "parameters"]
MIN_DRAWN = 0.002  # measured: 0.004 (eigenvalues) to 0.11 (NIS); axes only: 0

PROBE = """
<script>
window.addEventListener('load', () => {
  const box = (e) => {
    const r = e.getBoundingClientRect();
    return {x: r.left + window.scrollX, y: r.top + window.scrollY, w: r.width, h: r.height};
  };
  const out = {height: document.documentElement.scrollHeight, figures: {}, panels: {}, tables: {}};
  document.querySelectorAll('figure.figure').forEach(f => { out.figures[f.id] = box(f); });
  document.querySelectorAll('svg.panel').forEach(s => {
    const b = box(s);
    b.elements = s.querySelectorAll('path,rect,circle,line,text').length;
    const legend = s.querySelector('g.legend');
    b.legend = legend ? box(legend) : null;
    out.panels[s.id] = b;
  });
  document.querySelectorAll('table[id]').forEach(t => { out.tables[t.id] = box(t); });
  const pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>
"""


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def chromium(binary, args, url):
    # --no-sandbox: CI runs as root, where Chromium's sandbox cannot start.
    cmd = [binary, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
           "--force-device-scale-factor=1", "--run-all-compositor-stages-before-draw",
           "--virtual-time-budget=5000"] + args + [url]
    # Headless Chromium now and then hangs on start-up on a loaded machine
    # (seen once in CI: the screenshot call never returned, while the same
    # page renders in under 10 s): one retry, then the hang is a failure.
    for attempt in (1, 2):
        try:
            return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  timeout=120, check=False)
        except subprocess.TimeoutExpired:
            if attempt == 2:
                fail("chromium did not finish in 120 s, twice: " + " ".join(cmd))
            print("chromium did not finish in 120 s; retrying once")


def main():
    if len(sys.argv) != 3:
        fail(__doc__)
    pemcal, browser = sys.argv[1], sys.argv[2]
    work = tempfile.mkdtemp(prefix="pemcal_report_browser_")
    report = os.path.join(work, "report.html")
    cal = subprocess.run([pemcal, "calibrate", "configs/accgyro.yaml", "--output",
                          os.path.join(work, "result.yaml"), "--report", report],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, check=False)
    if cal.returncode not in (0, 3):
        fail("calibrate exited %d: %s" % (cal.returncode, cal.stderr.decode()[-2000:]))
    html = open(report, encoding="utf-8").read()
    print("report: %d bytes" % len(html))

    # 1. Layout, with the probe.
    probed = os.path.join(work, "probed.html")
    with open(probed, "w", encoding="utf-8") as f:
        f.write(html.replace("</body>", PROBE + "</body>"))
    run = chromium(browser, ["--window-size=%d,1000" % WIDTH, "--dump-dom"], "file://" + probed)
    match = re.search(r'<pre id="probe">(.*?)</pre>', run.stdout.decode("utf-8", "replace"), re.S)
    if not match:
        fail("the probe did not run (chromium exit %d): %s" %
             (run.returncode, run.stderr.decode()[-2000:]))
    layout = json.loads(match.group(1).replace("&quot;", '"').replace("&amp;", "&"))
    for name in FIGURES:
        if name not in layout["figures"]:
            fail("figure '%s' is not in the page (found %s)" % (name, sorted(layout["figures"])))
        b = layout["figures"][name]
        if b["w"] < 300 or b["h"] < 150:
            fail("figure '%s' is laid out %.0f x %.0f px" % (name, b["w"], b["h"]))
    for name in TABLES:
        if name not in layout["tables"] or layout["tables"][name]["h"] < 20:
            fail("table '%s' missing or empty" % name)
    for panel in ["sphere-1", "sphere-2", "sphere-3"]:
        if panel not in layout["panels"]:
            fail("sphere projection %s missing" % panel)
    for pid, b in layout["panels"].items():
        if b["elements"] < 10:
            fail("panel %s draws %d elements" % (pid, b["elements"]))

    # 2. The unmodified page, whole, as pixels.
    height = int(layout["height"]) + 20
    png = os.path.join(work, "report.png")
    t0 = time.monotonic()
    shot = chromium(browser, ["--window-size=%d,%d" % (WIDTH, height), "--screenshot=" + png],
                    "file://" + report)
    render_s = time.monotonic() - t0
    if not os.path.exists(png):
        fail("no screenshot (chromium exit %d): %s" % (shot.returncode, shot.stderr.decode()[-2000:]))
    image = Image.open(png).convert("RGB")
    print("screenshot: %d x %d px, chromium render and capture %.2f s" %
          (image.width, image.height, render_s))
    if len(image.getcolors(maxcolors=1 << 20) or []) < 50:
        fail("the screenshot is blank or nearly so")

    def drawn(box):
        """Share of chromatic pixels in a box, its legend left out: the data is
        drawn in the palette's colours, the axes, grid, ticks and labels in
        greys (r = g = b)."""
        x0, y0 = int(box["x"]), int(box["y"])
        region = image.crop((x0, y0, int(box["x"] + box["w"]), int(box["y"] + box["h"])))
        legend = box.get("legend")
        count = total = 0
        for i, p in enumerate(region.getdata()):
            if legend:
                x, y = x0 + i % region.width, y0 + i // region.width
                if (legend["x"] <= x < legend["x"] + legend["w"] and
                        legend["y"] <= y < legend["y"] + legend["h"]):
                    continue
            total += 1
            count += max(p) - min(p) > 40
        return count / max(1, total), len(region.getcolors(maxcolors=1 << 20) or [])

    # Every panel holds its data: three sphere projections, not one drawn
    # and two blank; a panel with axes and legend only has no chromatic pixel.
    for pid, b in sorted(layout["panels"].items()):
        share, colours = drawn(b)
        print("panel %-14s drawn %.4f, %d colours" % (pid, share, colours))
        if share < MIN_DRAWN or colours < 8:
            fail("panel '%s' looks empty in the screenshot (drawn %.4f, %d colours)" %
                 (pid, share, colours))
    print("ok: %d figures, %d panels rendered" % (len(FIGURES), len(layout["panels"])))


if __name__ == "__main__":
    main()
