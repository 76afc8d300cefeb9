"""Checking an HTML page in a real browser: headless Chromium (Debian's ``chromium``
package, or the one named by $FLEXARM_CHROMIUM) driven by Playwright for Python. Where either
is missing the calling test is skipped with the reason; ``make test`` installs both where it
can (.ci/system-packages.sh, the Makefile's pip line)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

import pytest


def chromium() -> str:
    """The Chromium executable, or skip the test saying why there is none."""
    path = os.environ.get("FLEXARM_CHROMIUM") or next(
        (p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None
    )
    if path is None:
        pytest.skip(
            "no Chromium to check the page in: install Debian's chromium package "
            "(make test does, as root) or set FLEXARM_CHROMIUM"
        )
    return path


def load_page(page_file: Path) -> dict[str, Any]:
    """Open ``page_file`` in headless Chromium and report what a reader would see: each
    image's natural width (0: it did not load), the console errors and uncaught exceptions,
    the rows of each table (header row included) and the page's title."""
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="needs Playwright for Python (make test installs it)"
    )
    executable = chromium()
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        # --no-sandbox: the tests run as root in CI, where Chromium's sandbox will not start
        browser = p.chromium.launch(executable_path=executable, args=["--no-sandbox"])
        try:
            page = browser.new_page()
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("requestfailed", lambda r: errors.append(f"failed to load {r.url}"))
            page.goto(page_file.resolve().as_uri(), wait_until="load")
            seen = page.evaluate(
                """() => ({
                    images: [...document.images].map(i => i.complete ? i.naturalWidth : 0),
                    tables: [...document.querySelectorAll('table')].map(t => t.rows.length),
                    title: document.title,
                })"""
            )
        finally:
            browser.close()
    return {**seen, "errors": errors}
