"""The browser tests' fixture: Chromium and Playwright are there, or the test skips (fails in
CI, where ``VIZ_APP_REQUIRE_BROWSER`` is set)."""

from __future__ import annotations

import pytest

from tests.viz_app.browser.chromium import CHROMIUM, require_browser


@pytest.fixture(scope="module")
def browser_ok() -> None:
    if not CHROMIUM.exists():
        if require_browser():
            pytest.fail(f"{CHROMIUM} missing and VIZ_APP_REQUIRE_BROWSER is set")
        pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium)")
    try:
        import playwright  # noqa: F401
    except ImportError:
        if require_browser():
            pytest.fail("playwright missing and VIZ_APP_REQUIRE_BROWSER is set")
        pytest.skip("playwright not installed")
