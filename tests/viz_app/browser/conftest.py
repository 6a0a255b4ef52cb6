"""The browser tests' fixture: Chromium and Playwright are there, or the test skips (fails in
CI, where ``VIZ_APP_REQUIRE_BROWSER`` is set). The tests of this folder share one Chromium, each
page in a context of its own (``chromium.shared_browser``); it closes after the folder's last
test, before any other test runs (Playwright's event loop stays out of theirs)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.viz_app.browser.chromium import CHROMIUM, require_browser, shared_browser


def _chromium_or_skip() -> None:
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


@pytest.fixture(scope="package")
def one_chromium() -> Iterator[None]:
    _chromium_or_skip()
    with shared_browser():
        yield


@pytest.fixture(scope="module")
def browser_ok(one_chromium: None) -> None:
    """Chromium is there, and the shared one runs."""
