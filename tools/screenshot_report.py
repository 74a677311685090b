"""Screenshot an evaluation report in headless Chromium (for docs/eval-report.png).

Usage: ``python tools/screenshot_report.py [REPORT.html] [OUT.png]``; without a report, the demo's
simulated study is analysed first into a temporary folder.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip


def main() -> None:
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "docs" / "eval-report.png"
    with tempfile.TemporaryDirectory() as tmp:
        if len(sys.argv) > 1:
            report = Path(sys.argv[1])
        else:
            from facecast.demo.study import run_study_demo

            report = run_study_demo(tmp).report
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=ARGS)
            page = browser.new_page(viewport={"width": 1100, "height": 1300})
            page.goto(report.resolve().as_uri())
            page.locator("h2", has_text="Generalised Jaccard").scroll_into_view_if_needed()
            page.screenshot(path=str(out))
            browser.close()
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
