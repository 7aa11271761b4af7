"""report.html in headless Chromium (Debian's chromium package): `kickscope compare` over three tiny runs of
the dam break (two rendered, one of them stopped at its first kick), then the page as Chromium builds it, its scripts run and its pictures
loaded or failed (--dump-dom with --virtual-time-budget), and a screenshot.

usage: python3 check_report_html.py KICKSCOPE WORK_DIR   (exit 77, skipped, where chromium is missing)

Checks: one table row per run; #sort=wall_seconds and #sort=-wall_seconds (the page's linked view, the
same sortBy as a click on the header) order the rows by report.json's wall_seconds both ways; the kick's
picture is in its row; #open=all shows the rendered runs' GIF, plots and kick picture as loaded images,
and a picture removed from the disk as missing;
the screenshot is a PNG of the window's size and not blank. Prints what it saw; exits 1 at the first
failure."""
import html.parser
import json
import os
import pathlib
import shutil
import struct
import subprocess
import sys
import time

SOURCE = pathlib.Path(__file__).resolve().parents[2]
WINDOW = (1280, 1600)


class Page(html.parser.HTMLParser):
    """The rows of the runs table (data-name, in order), the images and the 'missing' notes of the page."""

    def __init__(self, text):
        super().__init__()
        self.rows, self.images, self.missing = [], [], 0
        self.feed(text)

    def handle_starttag(self, tag, attributes):
        attributes = dict(attributes)
        classes = (attributes.get("class") or "").split()
        if tag == "tr" and "run" in classes:
            self.rows.append(attributes["data-name"])
        if tag == "img":
            self.images.append(attributes["src"])
        if tag == "span" and "missing" in classes:
            self.missing += 1


def fail(message):
    print("FAILED: " + message)
    sys.exit(1)


def chromium(browser, work, page, view, *options):
    """Chromium's output for `page` with `#view`, in a profile of its own (tests run side by side)."""
    command = [browser, "--headless", "--no-sandbox", "--disable-gpu", f"--user-data-dir={work / 'profile'}",
               "--virtual-time-budget=5000", *options, f"{page.as_uri()}#{view}"]
    return subprocess.run(command, check=True, capture_output=True, text=True, timeout=120).stdout


def main(kickscope, work):
    browser = shutil.which("chromium")
    if not browser:
        print("skipped: chromium not found (Debian's chromium package)")
        sys.exit(77)
    shutil.rmtree(work, ignore_errors=True)
    started = time.monotonic()
    runs = {"apic": [], "flip": ["solver.transfer=flip"], "kick": ["solver.dt=0.002", "probes.policy=stop_at_kick"]}
    environment = dict(os.environ, OMP_WAIT_POLICY="passive")
    for name, overrides in runs.items():
        sets = [word for o in overrides + ["output.frame_interval=0.01", "output.checkpoint_interval=0"]
                for word in ("--set", o)]
        subprocess.run([kickscope, "run", str(SOURCE / "cases" / "dam_break.json"), "--out", str(work / name),
                        "--threads", "1", "--end-time", "0.02", "--quiet", *sets], check=True, env=environment)
    for name in ("apic", "kick"):
        subprocess.run([kickscope, "render", str(work / name), "--quiet"], check=True, env=environment)
    subprocess.run([kickscope, "compare", *(str(work / name) for name in runs), "--out", str(work / "report"),
                    "--quiet"], check=True, env=environment)
    page = work / "report" / "report.html"
    report = json.loads((work / "report" / "report.json").read_text())

    shown = Page(chromium(browser, work, page, "", "--dump-dom"))
    if sorted(shown.rows) != sorted(runs):
        fail(f"the table's rows are {shown.rows}, the runs {sorted(runs)}")
    print(f"rows: {shown.rows} (the report's ranking {report['ranking']})")
    pictures = {run["name"]: run.get("pictures", {}) for run in report["runs"]}
    if "first_kick" not in pictures["kick"] or shown.images != [pictures["kick"]["first_kick"]]:
        fail(f"the table shows images {shown.images}; the kick run's pictures are {pictures['kick']}")
    print(f"the first kick's picture in its row: {shown.images[0]}")
    wall = {run["name"]: run["metrics"]["wall_seconds"] for run in report["runs"]}
    for view, largest_first in (("sort=wall_seconds", False), ("sort=-wall_seconds", True)):
        rows = Page(chromium(browser, work, page, view, "--dump-dom")).rows
        expected = sorted(runs, key=lambda name: wall[name], reverse=largest_first)
        if rows != expected:
            fail(f"#{view} shows {rows}, wall_seconds {wall} orders them {expected}")
        print(f"#{view}: {rows}")

    opened = Page(chromium(browser, work, page, "open=all", "--dump-dom"))
    expected = sorted([pictures["kick"]["first_kick"], *pictures["apic"].values(), *pictures["kick"].values()])
    if sorted(opened.images) != expected or opened.missing != 1:
        fail(f"#open=all shows images {opened.images} and {opened.missing} notes of missing pictures; "
             f"expected {expected} and 1 (flip, not rendered)")
    print(f"#open=all: {len(opened.images)} pictures loaded")

    screenshot = work / "report.png"
    chromium(browser, work, page, "open=all", f"--screenshot={screenshot}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
             "--hide-scrollbars")
    png = screenshot.read_bytes()
    size = struct.unpack(">II", png[16:24]) if png[:8] == b"\x89PNG\r\n\x1a\n" else None
    if size != WINDOW or len(png) < 50_000:
        fail(f"the screenshot is {len(png)} bytes, size {size}; expected a PNG of {WINDOW} over 50 kB")
    print(f"screenshot: {size[0]} x {size[1]} PNG, {len(png)} bytes")

    (work / "apic" / "render" / "energy.png").unlink()
    damaged = Page(chromium(browser, work, page, "open=all", "--dump-dom"))
    if pictures["apic"]["energy"] in damaged.images or damaged.missing != 2:
        fail(f"with energy.png removed the page shows {damaged.images} and {damaged.missing} missing notes")
    print("a removed picture is shown as missing")
    print(f"done in {time.monotonic() - started:.1f} s")
    shutil.rmtree(work)


if __name__ == "__main__":
    main(sys.argv[1], pathlib.Path(sys.argv[2]))
