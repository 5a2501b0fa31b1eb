"""Open an HTML page in headless Chromium: image natural widths, console errors, screenshot.

Used by tests/test_report.py and docs/hooks/screenshot.py.  With selenium and chromedriver it
drives the browser over WebDriver; without them it falls back to the chromium binary alone
(``--dump-dom`` of a copy of the page with a small probe script, ``--enable-logging`` for the
console, ``--screenshot``).  :func:`find_chromium` returns None when no browser is installed
(the callers skip).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-dev-shm-usage"]


@dataclass
class PageCheck:
    image_widths: list[int]     # naturalWidth of every <img>
    console_errors: list[str]   # SEVERE console messages
    title: str
    driver: str                 # "selenium" or "chromium"


def find_chromium() -> str | None:
    for name in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser", "google-chrome"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def find_chromedriver() -> str | None:
    return shutil.which("chromedriver")


def check_page(page: Path, screenshot: Path | None = None, width: int = 1280,
               max_height: int = 16000) -> PageCheck:
    """Load ``page`` (a file) and report its images and console errors; optionally save a
    screenshot of the page (its top ``max_height`` pixels)."""
    try:
        import selenium  # noqa: F401
        have_selenium = find_chromedriver() is not None
    except ImportError:
        have_selenium = False
    if have_selenium:
        return _with_selenium(page, screenshot, width, max_height)
    return _with_binary(page, screenshot, width, max_height)


def _with_selenium(page: Path, screenshot: Path | None, width: int,
                   max_height: int) -> PageCheck:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    for f in FLAGS:
        opts.add_argument(f)
    opts.add_argument(f"--window-size={width},1000")
    opts.binary_location = find_chromium() or ""
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=opts, service=Service(find_chromedriver()))
    try:
        driver.get(page.resolve().as_uri())
        driver.execute_script("return document.readyState")
        widths = driver.execute_script(
            "return Array.from(document.images).map(i => i.complete ? i.naturalWidth : 0)")
        logs = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        if screenshot is not None:
            height = driver.execute_script("return document.documentElement.scrollHeight")
            driver.set_window_size(width, min(int(height) + 40, max_height))
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            driver.save_screenshot(str(screenshot))
        return PageCheck(list(widths), logs, driver.title, "selenium")
    finally:
        driver.quit()


_PROBE = ("<script>window.addEventListener('load', function () {"
          "var w = Array.from(document.images).map(function (i) { return i.naturalWidth; });"
          "document.body.setAttribute('data-widths', JSON.stringify(w)); });</script>")


def _with_binary(page: Path, screenshot: Path | None, width: int,
                 max_height: int) -> PageCheck:
    chromium = find_chromium()
    if chromium is None:
        raise FileNotFoundError("chromium not found")
    with tempfile.TemporaryDirectory() as tmp:
        probe = Path(tmp) / "probe.html"
        probe.write_text(page.read_text().replace("</body>", _PROBE + "</body>"))
        run = subprocess.run([chromium, *FLAGS, "--enable-logging=stderr", "--v=0",
                              f"--user-data-dir={tmp}/profile", "--virtual-time-budget=5000",
                              "--dump-dom", probe.as_uri()],
                             capture_output=True, text=True, timeout=120)
        m = re.search(r'data-widths="([^"]*)"', run.stdout)
        widths = json.loads(m.group(1).replace("&quot;", '"')) if m else []
        errors = [line for line in run.stderr.splitlines()
                  if "CONSOLE" in line and ("ERROR" in line or "Uncaught" in line)]
        t = re.search(r"<title>(.*?)</title>", run.stdout, re.S)
        if screenshot is not None:
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            subprocess.run([chromium, *FLAGS, f"--user-data-dir={tmp}/profile2",
                            f"--window-size={width},{min(max_height, 4000)}",
                            f"--screenshot={screenshot}",
                            page.resolve().as_uri()], capture_output=True, timeout=120)
    return PageCheck(widths, errors, t.group(1) if t else "", "chromium")


if __name__ == "__main__":
    # python tests/browser.py PAGE.html SHOT.png [MAX_HEIGHT]: check a page, save a screenshot
    import sys

    result = check_page(Path(sys.argv[1]), Path(sys.argv[2]),
                        max_height=int(sys.argv[3]) if len(sys.argv) > 3 else 2600)
    print(result)
    sys.exit(0 if all(w > 0 for w in result.image_widths) and not result.console_errors else 1)
