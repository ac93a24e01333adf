#!/usr/bin/env python3
"""The screenshot of docs/MONITOR.md: ``clutchctl monitor --simulate`` in a subprocess, its page
in headless chromium (Playwright driving Debian's /usr/bin/chromium: Playwright's own browser
download cannot work on this project's machines), a screenshot once the plot holds --seconds of
data.

    .venv/bin/python tools/monitor_screenshot.py docs/monitor.png [--seconds 8] [-- MONITOR_ARGS]

Needs the test extra (playwright) and ``apt-get install chromium``; CHROMIUM=PATH for another
binary. tests/python/test_monitor.py uses :func:`browser` and runs this too.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import re
import shutil
import subprocess
import sys
import time
from typing import Iterator, List, Optional

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


@contextlib.contextmanager
def browser() -> Iterator[object]:
    """A headless chromium driven by Playwright; a clear failure when either is missing."""
    if not (os.path.isfile(CHROMIUM) or shutil.which(CHROMIUM)):
        raise SystemExit(f"{CHROMIUM} not found: apt-get install chromium (or set CHROMIUM=PATH)")
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        # --no-sandbox: CI runs as root, where chromium's sandbox refuses to start.
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, timeout=120_000,
                               args=["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"])
        try:
            yield b
        finally:
            b.close()


def main(argv: Optional[List[str]] = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="the PNG to write")
    ap.add_argument("--seconds", type=float, default=8.0, help="seconds of data on the plot (default 8)")
    ap.add_argument("monitor_args", nargs="*", help="more arguments of clutchctl monitor (after --)")
    args = ap.parse_args(argv)
    cmd = [sys.executable, "-m", "clutchctl", "monitor", "--simulate", "--port", "0", *args.monitor_args]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        m = re.search(r"on (http://\S+)", line)
        if not m:
            raise SystemExit(f"clutchctl monitor did not start: {line}{proc.stderr.read()}")
        with browser() as b:
            page = b.new_page(viewport={"width": 1280, "height": 860})
            page.goto(m.group(1))
            page.wait_for_function("window.monitorState && window.monitorState.rows.length > 0", timeout=60_000)
            t0 = page.evaluate("window.monitorState.rows[0][0]")
            page.wait_for_function(f"window.monitorState.rows.slice(-1)[0][0] > {t0 + args.seconds}",
                                   timeout=int(60_000 + 20_000 * args.seconds))
            time.sleep(0.3)  # one more push and frame drawn
            page.screenshot(path=args.out, full_page=True)
            info = {"rows": page.evaluate("window.monitorState.rows.length"),
                    "source": page.inner_text("#source")}
    finally:
        proc.terminate()
        proc.communicate(timeout=20)  # and the pipes closed
    print(f"{args.out}: {info['rows']} rows of {info['source']}")
    return info


if __name__ == "__main__":
    main()
