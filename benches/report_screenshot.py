#!/usr/bin/env python3
"""A screenshot of a run's report.html in headless Chromium, for the docs: the top of the page
at a reader's window width.

    python3 benches/report_screenshot.py runs/pipelines/cartpole-s0 docs/report/cartpole_report.png

The run is a `magnets pipeline` run directory (`benches/pipelines.py` makes CartPole's);
`magnets report DIR` writes its page again first, from this binary.
"""
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    run, out = sys.argv[1], sys.argv[2]
    subprocess.run([os.path.join(ROOT, "target", "release", "magnets"), "report", run], check=True)
    page = "file://" + os.path.abspath(os.path.join(run, "report.html"))
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(["chromium", "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        f"--user-data-dir={profile}", "--window-size=1100,1500", f"--screenshot={os.path.abspath(out)}",
                        page], check=True, capture_output=True)
    print("wrote", out)


if __name__ == "__main__":
    main()
