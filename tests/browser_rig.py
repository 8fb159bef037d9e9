"""Debian's headless Chromium driven by Selenium through the Debian chromedriver (never a download)."""

import os
import shutil
from typing import Any, Iterator

import pytest

CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
needs_chromium = pytest.mark.skipif(not (CHROMIUM and CHROMEDRIVER),
                                    reason="needs Debian's chromium and chromium-driver (apt-get install ...)")


def chromium(*args: str) -> Iterator[Any]:
    """A driver for a module fixture (`yield from chromium(...)`): headless, no sandbox, the given flags."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    os.environ["SE_OFFLINE"] = "true"  # never let selenium-manager fetch anything
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", *args):
        opts.add_argument(a)
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=opts)
    driver.set_script_timeout(20)
    try:
        yield driver
    finally:
        driver.quit()
