"""The live page in a real headless browser (Debian's chromium and chromedriver, driven by
selenium, loopback only): a known recording is replayed into the web view while the page
is open, and the page must show that recording's last tick.

Without chromium, chromedriver or selenium the test skips, except under CI=true, where it
fails: CI installs them (tools/ensure-system-deps.sh, the host's test extra), so a CI run
must not pass without the browser check.
"""

from __future__ import annotations

import math
import os
import shutil
import threading
from pathlib import Path

import pytest

from live_recordings import FINAL_STATES, write_known_run
from syncgraph.live.feed import replay
from syncgraph.live.state import LiveState
from syncgraph.live.web import WebView
from syncgraph.recording.replay import replay as decode_log


def _browser() -> tuple[str, str]:
    """Paths of chromium and chromedriver; skip (or fail under CI) when something is missing."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    try:
        import selenium  # noqa: F401
        has_selenium = True
    except ImportError:
        has_selenium = False
    missing = [name for name, ok in (("chromium", chromium), ("chromedriver (Debian chromium-driver)", driver),
                                     ("selenium (the host's test extra)", has_selenium)) if not ok]
    if missing:
        why = f"the browser test needs {', '.join(missing)}; as root, tools/ensure-system-deps.sh installs them"
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must run the browser test: {why}")
        pytest.skip(why)
    return str(chromium), str(driver)


@pytest.fixture
def browser(tmp_path: Path, monkeypatch):  # noqa: ANN201
    chromium, driver_path = _browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    monkeypatch.setenv("SE_OFFLINE", "true")  # selenium must not try to download a driver or a browser
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--no-first-run", "--disable-extensions", f"--user-data-dir={tmp_path / 'chromium-profile'}"):
        opts.add_argument(arg)
    drv = webdriver.Chrome(service=Service(executable_path=driver_path), options=opts)
    drv.set_page_load_timeout(30)
    yield drv
    drv.quit()


def test_page_shows_the_values_of_a_replayed_recording(browser, tmp_path: Path) -> None:  # noqa: ANN001
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    write_known_run(tmp_path / "known", modules=5, ticks=40)
    _, rec, _ = decode_log(tmp_path / "known.sglog")  # what the recording holds, as the host decodes it
    with WebView(0, max_rate_hz=30) as web:
        assert web.url.startswith("http://127.0.0.1:")
        browser.get(web.url)
        text = lambda id_: browser.find_element(By.ID, id_).text  # noqa: E731
        assert text("tick") == "-"  # nothing yet: every value below came over the event stream
        WebDriverWait(browser, 10).until(lambda d: web.stream.clients == 1)  # the page's EventSource is open
        browser.execute_script("window.seenTicks = [];"
                               "events.addEventListener('message', (e) => seenTicks.push(JSON.parse(e.data).tick));")
        state = LiveState(source="replay known")
        state.feed(rec, 0, 1)
        web.update(state)
        WebDriverWait(browser, 10).until(lambda d: text("tick") == "0")  # the first tick reached the page
        player = threading.Thread(target=replay, args=(rec.slice(1), state, web.update),
                                  kwargs={"speed": 4.0}, daemon=True)
        player.start()
        WebDriverWait(browser, 20).until(lambda d: text("status") == "finished")
        player.join(5)

        last = len(rec) - 1
        assert text("tick") == str(int(rec.tick[last])) and text("source") == "replay known"
        assert text("r-left") == f"{rec.r_left[last]:.3f}" and text("r-right") == f"{rec.r_right[last]:.3f}"
        diff = abs(math.remainder(rec.psi_left[last] - rec.psi_right[last], 2 * math.pi))
        assert text("psi-diff") == f"{diff:.3f}"
        rows = browser.find_elements(By.CSS_SELECTOR, "#modules tbody tr")
        cells = [[c.text for c in row.find_elements(By.TAG_NAME, "td")] for row in rows]
        assert [c[1] for c in cells] == FINAL_STATES
        for m, c in enumerate(cells):
            assert c[0] == str(m)
            assert c[2] == f"{rec.angles[last, 2 * m]:.3f}" and c[3] == f"{rec.angles[last, 2 * m + 1]:.3f}"
            assert c[4] == str(int(rec.comparators[last, 2 * m])) and c[5] == str(int(rec.comparators[last, 2 * m + 1]))
        # The phase circle draws every leg of a module that is not deactivated; r(t) has every tick.
        legs = browser.find_elements(By.CSS_SELECTOR, "#legs circle")
        assert len(legs) == 2 * sum(s != "deactivated" for s in FINAL_STATES)
        points = browser.find_element(By.ID, "trace-left").get_attribute("points").split()
        assert len(points) == len(rec)
        seen = browser.execute_script("return window.seenTicks;")
        assert seen[-1] == last and seen == sorted(seen) and len(seen) >= 2  # it followed the replay live

