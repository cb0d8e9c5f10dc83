"""Optional manual check: drive notebooks/explorer.ipynb in a real browser (not run by CI).

Needs, besides the test extra: `pip install jupyterlab playwright` and Debian's chromium
(`apt-get install chromium`). Start JupyterLab in notebooks/:
    jupyter lab --no-browser --port 8899 --ip 127.0.0.1 --ServerApp.token='' --allow-root
then run `python tools/browser_check.py`: it runs all cells, moves the speed slider by
60 km/h, checks that the DAF line changes, and writes before.png / after.png here.
"""

import time

from playwright.sync_api import sync_playwright

URL = "http://127.0.0.1:8899/lab/tree/explorer.ipynb"
with sync_playwright() as p:
    b = p.chromium.launch(executable_path="/usr/bin/chromium", headless=True,
                          args=["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                                "--disable-component-update", "--disable-sync", "--no-first-run"])
    page = b.new_page(viewport={"width": 1500, "height": 1100})
    page.goto(URL)
    page.wait_for_selector(".jp-Notebook", timeout=60000)
    time.sleep(3)
    page.keyboard.press("Escape")
    # Run all cells via the command palette-free shortcut: menu Run > Run All Cells
    page.click("text=Run", timeout=10000)
    page.click("text=Run All Cells", timeout=10000)
    page.wait_for_selector(".widget-slider", timeout=120000)
    page.wait_for_function("() => [...document.querySelectorAll('.widget-html-content')].some(e => e.textContent.includes('DAF contact'))", timeout=120000)
    status = [e.inner_text() for e in page.query_selector_all(".widget-html-content") if "DAF" in e.inner_text()]
    print("status before:", status[0])
    page.screenshot(path="before.png", full_page=False)
    # move the speed slider: click its handle and press the arrow key 6 times (60 km/h)
    handle = page.query_selector_all(".widget-slider .noUi-handle")[0]
    handle.click()
    for _ in range(6):
        page.keyboard.press("ArrowLeft")
    page.wait_for_function("(s) => [...document.querySelectorAll('.widget-html-content')].some(e => e.textContent.includes('DAF contact') && e.textContent !== s)", arg=status[0], timeout=120000)
    time.sleep(2)
    status2 = [e.inner_text() for e in page.query_selector_all(".widget-html-content") if "DAF" in e.inner_text()]
    speed = page.query_selector_all(".widget-readout")[0].inner_text()
    print("slider readout:", speed, "status after:", status2[0])
    page.screenshot(path="after.png", full_page=False)
    b.close()
