"""Size and layout of a report in headless Chromium: bytes, page height, tables wider than the window.

    python benchmarks/report_layout.py demo-output/report.html [WIDTH] [--screenshot FILE]

Prints one JSON line: file size [bytes], page height and width [px] at ``WIDTH`` (default 1280),
number of tables and of tables overflowing the window, images and images that failed to decode.
A copy of the report gets a measuring script (the report itself has none); ``--screenshot``
also writes a full-page PNG at that width. Needs Debian's ``chromium`` at /usr/bin/chromium.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
SCRIPT = """<script>
window.addEventListener('load', () => {
  const vw = document.documentElement.clientWidth;
  const tables = [...document.querySelectorAll('table')];
  const r = {height: document.documentElement.scrollHeight, width: document.documentElement.scrollWidth, window: vw,
             tables: tables.length, overflowing: tables.filter(t => t.getBoundingClientRect().right > vw + 0.5).length,
             images: document.images.length,
             broken: [...document.images].filter(i => !i.complete || i.naturalWidth === 0).length};
  const pre = document.createElement('pre'); pre.id = 'measure'; pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
});
</script>"""
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--force-device-scale-factor=1",
         "--disable-background-networking", "--no-first-run"]


def measure(report: Path, width: int = 1280) -> dict:
    tmp = Path(tempfile.mkdtemp(prefix="report-layout-"))
    page = tmp / "page.html"
    page.write_text(report.read_text(encoding="utf-8").replace("</body>", SCRIPT + "</body>"), encoding="utf-8")
    done = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp / 'profile'}", f"--window-size={width},900",
                           "--virtual-time-budget=10000", "--dump-dom", page.as_uri()],
                          capture_output=True, text=True, timeout=180)
    found = re.search(r'<pre id="measure">(.*?)</pre>', done.stdout, re.S)
    if not found:
        raise SystemExit(f"no measurement from chromium: {done.stderr[-500:]}")
    return {"file": str(report), "bytes": report.stat().st_size, **json.loads(found.group(1))}


def main(argv: list[str]) -> int:
    shot = None
    if "--screenshot" in argv:
        i = argv.index("--screenshot")
        shot = argv[i + 1]
        argv = argv[:i] + argv[i + 2:]
    report = Path(argv[0])
    width = int(argv[1]) if len(argv) > 1 else 1280
    result = measure(report, width)
    print(json.dumps(result))
    if shot:
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp}", f"--window-size={width},{result['height']}",
                            f"--screenshot={Path(shot).resolve()}", report.resolve().as_uri()],
                           capture_output=True, text=True, timeout=300)
        print(f"screenshot {shot}: {Path(shot).stat().st_size} bytes, {width} x {result['height']} px")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
