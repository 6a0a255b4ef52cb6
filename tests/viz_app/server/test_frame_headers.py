"""No other page may frame the app: every HTTP answer of the server carries X-Frame-Options
and a frame-ancestors policy (viser's page and files, the deep-link and lead routes)."""

from __future__ import annotations

import urllib.error
import urllib.request
from collections.abc import Iterator

import pytest

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for
from viz_app.server.serve import App, build_app


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    served = build_app(args_for(SAMPLES / "sample.csv", particles=1000, classroom=True))
    yield served
    served.stop()


class NoRedirect(urllib.request.HTTPRedirectHandler):
    def redirect_request(self, *a, **k):  # type: ignore[no-untyped-def]
        return None


def _headers(url: str) -> tuple[int, dict[str, str]]:
    opener = urllib.request.build_opener(NoRedirect)
    try:
        with opener.open(url, timeout=30) as r:
            return r.status, dict(r.headers)
    except urllib.error.HTTPError as err:  # 3xx, 403, 404: still an answer of the server
        return err.code, dict(err.headers)


def test_every_answer_forbids_framing(app: App) -> None:
    base = f"http://127.0.0.1:{app.port}"
    answers = {path: _headers(base + path) for path in (
        "/", "/view/t=5&tab=mass", "/?t=5", "/lead/not-the-token", "/no-such-file.js",
        "/tab/not-a-nonce/Wind")}
    assert answers["/"][0] == 200 and answers["/view/t=5&tab=mass"][0] == 200
    assert answers["/?t=5"][0] == 302 and answers["/lead/not-the-token"][0] == 403
    for path, (_, headers) in answers.items():
        assert headers.get("X-Frame-Options") == "DENY", path
        assert headers.get("Content-Security-Policy") == "frame-ancestors 'self'", path


def test_the_lead_cookie_is_named_for_the_port(app: App) -> None:
    assert app.classroom is not None
    status, headers = _headers(f"http://127.0.0.1:{app.port}{app.lead_path}")
    assert status == 303
    assert headers["Set-Cookie"].startswith(f"viz_app_lead_{app.port}={app.classroom.token};")
    assert "HttpOnly" in headers["Set-Cookie"] and "SameSite=Strict" in headers["Set-Cookie"]
