"""`report.html` in a real headless browser (Debian's Chromium through Selenium and ChromeDriver): the page loads from
a file with no network, a column sorts on a click, a front point's hover text is the case's metrics.json values, and
a method's checkbox hides its points. `.ci/run` installs Chromium and sets TSBENCH_REQUIRE_BROWSER=1, so there the
test fails rather than skips when no browser is found."""
import json
import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("TSBENCH_BIN", str(ROOT / "target" / "release" / "tsbench"))
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
DRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"


def browser():
    have = os.path.exists(CHROMIUM) and os.path.exists(DRIVER)
    try:
        from selenium import webdriver  # noqa: F401
    except ImportError:
        have = False
    if not have:
        if os.environ.get("TSBENCH_REQUIRE_BROWSER") == "1":
            pytest.fail(f"no browser: need {CHROMIUM}, {DRIVER} and the selenium package")
        pytest.skip("no Chromium/ChromeDriver/selenium here")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--window-size=1400,1000"):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(DRIVER), options=options)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("html") / "out"
    sets = ['methods=["ns","ts_hd","constant"]', "variants=[]", "settle_time=0.0",
            'sweeps=[{method="constant", axes={"baselines.constant.c"=[0.6, 0.8]}}]']
    args = [BIN, "run", str(ROOT / "experiments" / "planar4r_hierarchy.toml"), "--out", str(out), "--quiet"]
    for s in sets:
        args += ["--set", s]
    done = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return out


def test_the_page_sorts_hovers_and_toggles_like_metrics_json_says(report):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    metrics = json.loads((report / "metrics.json").read_text())
    page = (report / "report.html").read_text()
    assert "http://" not in page.replace("http://www.w3.org/", "") and "https://" not in page, "no network"
    driver = browser()
    try:
        driver.get((report / "report.html").as_uri())
        rows = driver.find_elements(By.CSS_SELECTOR, "#cases tbody tr")
        assert len(rows) == len(metrics)
        # sort by cycle time: one click ascending, a second descending
        header = driver.find_element(By.XPATH, "//table[@id='cases']//th[@title='cycle_time']")
        header.click()
        ids = [r.find_elements(By.TAG_NAME, "td")[0].text for r in
               driver.find_elements(By.CSS_SELECTOR, "#cases tbody tr")]
        expected = sorted(metrics, key=lambda c: (metrics[c]["cycle_time"], ids.index(c)))
        assert ids == expected
        header.click()
        times = [metrics[r.find_elements(By.TAG_NAME, "td")[0].text]["cycle_time"] for r in
                 driver.find_elements(By.CSS_SELECTOR, "#cases tbody tr")]
        assert times == sorted(times, reverse=True)
        # hover one point of the fronts: its tooltip is the case's id and metrics
        case = "planar4r_hierarchy/constant/c=0.6"
        point = driver.find_element(By.CSS_SELECTOR, f"circle[data-id='{case}']")
        ActionChains(driver).move_to_element(point).perform()
        tip = driver.find_element(By.ID, "tooltip")
        assert tip.is_displayed()
        lines = tip.text.splitlines()
        assert lines[0] == case
        shown = dict(line.split(" = ") for line in lines[2:])
        assert float(shown["cycle_time"]) == metrics[case]["cycle_time"]
        assert float(shown["h_mean_sigma"]) == metrics[case]["h_mean_sigma"]
        assert float(shown["hd_gap_mean_sigma"]) == metrics[case]["hd_gap_mean_sigma"]
        # a method's checkbox hides its points
        box = driver.find_element(By.CSS_SELECTOR, ".toggles input[data-method='constant']")
        box.click()
        hidden = driver.find_elements(By.CSS_SELECTOR, "circle[data-method='constant']")
        assert len(hidden) == 3 and not any(c.is_displayed() for c in hidden)
        assert all(c.is_displayed() for c in driver.find_elements(By.CSS_SELECTOR, "circle[data-method='ns']"))
    finally:
        driver.quit()
