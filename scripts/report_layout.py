"""Check a report page's layout in a headless Chromium at a given window width.

Loads ``REPORT/index.html`` (a copy with a measuring script added; the report is not changed)
and prints: the viewport and the page's scroll width (the page must not scroll sideways), the
page height, the tables that scroll inside their own box (wider than the page; they stay
readable), and how many images loaded.  With ``--screenshot PNG`` it also saves the whole page.

    python scripts/report_layout.py REPORT [--width 1280] [--screenshot page.png] [--json]

Exit status 0 when the page fits its width and every image loads, 1 otherwise, 2 without a
Chromium (``chromium``, ``chromium-browser`` or ``google-chrome`` on PATH, or ``--browser``).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

MEASURE = """<script>
window.addEventListener('load', function () {
  var vw = document.documentElement.clientWidth;
  var out = {viewport: vw, scroll_width: document.documentElement.scrollWidth,
             height: document.documentElement.scrollHeight, scrolling_tables: [], images: 0, broken: []};
  document.querySelectorAll('table').forEach(function (t) {
    if (t.scrollWidth > t.clientWidth + 1) {
      var s = t.closest('section');
      out.scrolling_tables.push({section: s ? s.id : '', width: t.scrollWidth, box: t.clientWidth});
    }
  });
  document.querySelectorAll('img').forEach(function (im) {
    out.images += 1;
    if (!(im.complete && im.naturalWidth > 0)) out.broken.push(im.getAttribute('src'));
  });
  var p = document.createElement('pre'); p.id = 'vts-layout'; p.textContent = JSON.stringify(out);
  document.body.appendChild(p);
});
</script>
"""


def _browser(name: str | None) -> str | None:
    for cand in ([name] if name else ["chromium", "chromium-browser", "google-chrome"]):
        path = shutil.which(cand)
        if path:
            return path
    return None


def measure(report: Path, width: int, browser: str) -> dict:
    page = (report / "index.html").read_text(encoding="utf-8")
    with tempfile.NamedTemporaryFile("w", suffix=".html", dir=report, delete=False, encoding="utf-8") as fh:
        fh.write(page.replace("</body>", MEASURE + "</body>", 1))
        probe = Path(fh.name)
    try:
        out = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", f"--window-size={width},900",
                              "--virtual-time-budget=10000", "--dump-dom", probe.as_uri()],
                             capture_output=True, text=True, timeout=180)
    finally:
        probe.unlink()
    found = re.search(r'<pre id="vts-layout">(.*?)</pre>', out.stdout, re.S)
    if not found:
        raise RuntimeError(f"no measurement from {browser}: {out.stderr.strip()[-400:]}")
    return json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=Path, help="report directory (holds index.html)")
    ap.add_argument("--width", type=int, default=1280, help="window width [px]")
    ap.add_argument("--screenshot", type=Path, help="also save the whole page as PNG")
    ap.add_argument("--browser", help="Chromium executable")
    ap.add_argument("--json", action="store_true", help="also print one JSON line")
    args = ap.parse_args(argv)
    browser = _browser(args.browser)
    if browser is None:
        print("no Chromium found (chromium, chromium-browser, google-chrome)", file=sys.stderr)
        return 2
    m = measure(args.report, args.width, browser)
    fits = m["scroll_width"] <= m["viewport"]
    print(f"window {args.width} px: viewport {m['viewport']} px, page scroll width {m['scroll_width']} px "
          f"({'fits' if fits else 'SCROLLS SIDEWAYS'}), height {m['height']} px")
    for t in m["scrolling_tables"]:
        print(f"  table in section '{t['section']}' scrolls in its box: {t['width']} px in {t['box']} px")
    print(f"images: {m['images']} loaded {m['images'] - len(m['broken'])}"
          + (f", broken: {', '.join(m['broken'][:10])}" if m["broken"] else ""))
    if args.screenshot:
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        f"--window-size={args.width},{m['height']}", "--virtual-time-budget=10000",
                        f"--screenshot={args.screenshot.resolve()}", (args.report / "index.html").resolve().as_uri()],
                       capture_output=True, timeout=180, check=False)
        print(f"screenshot: {args.screenshot}")
    if args.json:
        print(json.dumps(dict(m, width=args.width, fits=fits)))
    return 0 if fits and not m["broken"] else 1


if __name__ == "__main__":
    sys.exit(main())
