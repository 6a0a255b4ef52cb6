"""Deep links, presets and classroom mode without a browser: the query's encoding, refusal of
bad values (the rest applied), the handshake that maps a link to its tab (two at once), the
lead token, and a class whose followers move with the lead while the shared cache runs each
wind setting once. Real viser servers, websocket clients that send a path and cookies."""

from __future__ import annotations

import os
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from websockets.datastructures import Headers
from websockets.http11 import Request, Response

from core import ParameterError
from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, done, join, wait_for
from viz_app.server.classroom import changed_fields, slack_for
from viz_app.server.links import Routes, lead_cookie, same_token, view_query
from viz_app.server.presets import load_presets, read_preset
from viz_app.server.serve import App, build_app
from viz_app.server.view_apply import capture
from viz_app.server.view_state import ViewState, decode, encode, slug
from viz_app.session.session import Session

# --- the query --------------------------------------------------------------------------------


def test_slug_is_how_labels_travel() -> None:
    assert slug("wind: S and K") == "wind-s-and-k"
    assert slug("mass: initialise") == "mass-initialise"
    assert slug("  P + Q ") == "p-q"


names = st.from_regex(r"[a-z][a-z0-9]{0,10}", fullmatch=True)
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False).map(lambda v: float(f"{v:g}"))


@given(st.builds(ViewState, time_s=st.none() | st.integers(0, 10**6), playing=st.none()
                 | st.booleans(), tab=st.none() | names, lesson=st.none() | names,
                 alpha=st.none() | finite, q=st.none() | finite, bin_ft=st.none()
                 | st.integers(1, 5000), noise=st.none() | names, seed=st.none()
                 | st.integers(0, 2**31), target=st.none() | names,
                 speed=st.none() | st.sampled_from(["1×", "10×", "300×"])))
def test_a_view_survives_its_query(v: ViewState) -> None:
    back, errors = decode(encode(v))
    assert errors == [] and back == v


def test_defaults_are_left_out_of_the_query() -> None:
    d = ViewState(time_s=100, alpha=0.5, tab="wind")
    assert encode(ViewState(time_s=100, alpha=3.0, tab="wind"), d) == "alpha=3"
    assert encode(d, d) == ""


@pytest.mark.parametrize("query, key", [
    ("t=abc", "t="), ("alpha=nan", "alpha="), ("q=inf", "q="), ("seed=1.5", "seed="),
    ("bogus=1", "bogus="), ("play=maybe", "play="), ("tab=" + "x" * 130, "tab="),
    ("target=<script>", "target="), ("t=1&t=2", "t=2"), ("particles=1e400", "particles="),
])
def test_a_bad_value_is_refused_and_the_rest_kept(query: str, key: str) -> None:
    v, errors = decode(query + "&r_alt=2")
    assert len(errors) == 1 and errors[0].startswith(key), errors
    assert v.r_alt == 2.0


def test_an_overlong_query_is_refused_whole() -> None:
    v, errors = decode("alpha=1&" + "x" * 5000)
    assert v == ViewState() and "characters long" in errors[0]


# --- on a running app -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def class_app() -> Iterator[App]:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000, classroom=True))
    yield app
    app.stop()


def _tools(s: Session):
    assert s.tools is not None
    return s.tools


def test_two_links_at_once_each_open_their_view(class_app: App) -> None:
    a, b = join(class_app, ("/view/alpha=2&t=100&lesson=wind-s-and-k&seed=3", None),
                ("/view/alpha=4.5&t=300&tab=mass", None))
    by_alpha = {s.wind.settings.alpha: s for s in (a, b)}
    assert set(by_alpha) == {2.0, 4.5}
    s2, s45 = by_alpha[2.0], by_alpha[4.5]
    assert (s2.playback.time_s, s2.mass.settings.seed) == (100, 3)
    assert s2.learn.controls.stage.value == "wind: S and K"
    assert s45.playback.time_s == 300 and s45.mass.settings.seed == 0
    for s in (a, b):
        assert _tools(s).refused == [] and not _tools(s).lead


def test_bad_values_are_refused_with_a_message_and_the_rest_applied(class_app: App) -> None:
    (s,) = join(class_app, ("/view/alpha=2&q=-1&bin=7&t=99999&tab=nope&lesson=wind-r-from-d"
                            "&particles=5&noise=n9&target=zzzzzz&type=XYZ1&seed=4&question=99"
                            "&speed=7x&file=other.csv&bogus=1&sigma_t=2&takeoff=full&ess=-1",
                            None))
    refused = " | ".join(_tools(s).refused)
    for key in ("q=-1", "bin=7", "t=99999", "tab ", "particles=5", "noise=n9",
                "target=zzzzzz", "type=XYZ1", "question=99", "speed=7", "file=", "bogus=",
                "sigma_t=2", "takeoff ", "ess=-1"):
        assert key in refused, key
    # what was refused stays in sight: the links folder opens on it, under the link
    assert _tools(s).folder._impl.props.expand_by_default
    assert "Not applied from the link" in str(_tools(s).note.content)
    assert "q=-1" in str(_tools(s).note.content)
    q0 = class_app.data.wind_defaults.q  # q kept its value, the file's kind's default
    assert s.wind.settings.alpha == 2.0 and s.wind.settings.q == q0
    assert s.wind.settings.bin_ft == 500.0 and s.mass.settings.seed == 4
    assert s.mass.settings.particles == 1000 and s.mass.settings.noise_model == "auto"
    assert (s.mass.settings.thrust_error, s.mass.settings.takeoff_eta_floor) == (0.1, None)
    assert s.learn.controls.stage.value == "wind: R from d"
    assert s.mass.runner.target == class_app.data.target
    # the controls hold what the tab runs with
    assert float(s.wind.controls.q.value) == q0 and s.wind.controls.bin_ft.value == "500"


def test_the_link_shown_opens_the_same_view(class_app: App) -> None:
    (s,) = join(class_app, ("/view/alpha=1.5&r_alt=5&t=700&kernel=paper&sigma=200&ess=0.5"
                            "&sigma_t=0.05&takeoff=reduced-75", None))
    tools = _tools(s)
    assert tools.refused == []
    m = s.mass.settings
    assert (m.resample_below, m.thrust_error, m.takeoff_eta_floor) == (0.5, 0.05, 0.75)
    tools.show_link()
    link = str(tools.link.value)
    assert link.startswith(f"http://127.0.0.1:{class_app.port}/view/")
    (again,) = join(class_app, (link.split(str(class_app.port), 1)[1], None))
    assert capture(again).without("tab") == capture(s).without("tab")
    assert again.mass.settings.sigma_kernel_mass_kg == 200.0


def test_only_the_token_leads(class_app: App) -> None:
    assert class_app.classroom is not None
    token = class_app.classroom.token
    name = f"viz_app_lead_{class_app.port}"  # the cookie of this server's port
    wrong, none, right, other_port = join(
        class_app, ("/", f"{name}=" + token[:-1] + "x"), ("/", None),
        ("/", f"other=1; {name}={token}"), ("/", f"viz_app_lead_{class_app.port + 1}={token}"))
    assert [_tools(s).lead for s in (wrong, none, right, other_port)] == [False, False, True,
                                                                         False]
    assert _tools(wrong).following() and _tools(none).following()
    assert not _tools(right).following()


def test_lead_token_check() -> None:
    assert same_token("abc", "abc") and not same_token("abd", "abc")
    assert not same_token(None, "abc") and not same_token("", "") and not same_token("x", None)
    assert lead_cookie(Headers([("Cookie", "a=1; viz_app_lead=tok")])) == "tok"
    assert lead_cookie(Headers([("Cookie", "garbage;;=")])) is None
    assert lead_cookie(Headers([("Cookie", "viz_app_lead_8080=tok")]), 8080) == "tok"
    assert lead_cookie(Headers([("Cookie", "viz_app_lead_8081=tok")]), 8080) is None
    routes = Routes("tok")
    routes.port = 8080
    bad = routes.answer(Request("/lead/nope", Headers()))
    assert isinstance(bad, Response) and bad.status_code == 403
    ok = routes.answer(Request("/lead/tok", Headers()))
    assert isinstance(ok, Response) and ok.status_code == 303
    assert ok.headers["Location"] == "/"
    assert "HttpOnly" in ok.headers["Set-Cookie"]
    assert "viz_app_lead_8080=tok" in ok.headers["Set-Cookie"]
    # without a classroom no lead link works
    off = Routes(None).answer(Request("/lead/", Headers()))
    assert isinstance(off, Response) and off.status_code == 403


def test_http_routes(class_app: App) -> None:
    base = f"http://127.0.0.1:{class_app.port}"
    page = urllib.request.urlopen(base + "/view/t=5&tab=mass", timeout=30).read()
    assert b"<html" in page[:200].lower()
    assert view_query("/view/t=5&lesson=wind-s-and-k") == "t=5&lesson=wind-s-and-k"

    class NoRedirect(urllib.request.HTTPRedirectHandler):
        def redirect_request(self, *a, **k):
            return None

    opener = urllib.request.build_opener(NoRedirect)
    with pytest.raises(urllib.error.HTTPError) as found:
        opener.open(base + "/?t=5&alpha=2", timeout=30)
    assert found.value.code == 302 and found.value.headers["Location"] == "/view/t=5&alpha=2"
    with pytest.raises(urllib.error.HTTPError) as missing:
        urllib.request.urlopen(base + "/tab/not-a-nonce/Wind", timeout=30)
    assert missing.value.code == 404
    # viser's own page and its ?websocket= stay as they were
    assert b"<html" in urllib.request.urlopen(base + "/", timeout=30).read()[:200].lower()


@pytest.fixture()
def fresh_class() -> Iterator[App]:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000, classroom=True))
    yield app
    app.stop()


def test_followers_move_with_the_lead_and_share_its_runs(fresh_class: App) -> None:
    class_app = fresh_class
    room = class_app.classroom
    assert room is not None
    lead, *followers = join(class_app, ("/", f"viz_app_lead_{class_app.port}={room.token}"),
                            ("/", None), ("/", None), ("/", None))
    off = followers[-1]
    with off.lock:
        off.tools.follow_box.value = False  # type: ignore[union-attr]
    wait_for(lambda: all(f.wind.settings == lead.wind.settings for f in followers[:2]), 120)
    runs = class_app.data.cache.wind_runs
    with lead.lock:
        lead.wind.controls.alpha.value = 3.25
        lead.playback.seek(1234)
        lead.learn.controls.stage.value = "wind: P + Q"
    wait_for(lambda: all(f.wind.settings.alpha == 3.25 and f.playback.time_s == 1234
                         and f.learn.controls.stage.value == "wind: P + Q"
                         for f in followers[:2]), 120)
    assert class_app.data.cache.wind_runs == runs + 1  # one run for the lead and its class
    assert off.wind.settings.alpha != 3.25 and off.playback.time_s != 1234
    # anonymous answer counts, shown to the lead
    f1, f2 = followers[:2]
    for f, choice in ((f1, 1), (f2, 1), (off, 0)):
        with f.lock:
            f.learn.controls.question.value = f.learn.controls.question.options[0]
            f.learn.show_question()
            f.learn.controls.answer.value = f.learn.controls.answer.options[1 + choice]
    wait_for(lambda: "(3 answered)" in str(lead.tools.class_text.content), 30)
    text = str(lead.tools.class_text.content)
    assert "A **1**" in text and "B **2**" in text and "2 of 3 tabs follow you" in text
    # a tab that leaves no longer counts
    class_app._disconnect(f1.client)
    wait_for(lambda: "(2 answered)" in str(lead.tools.class_text.content), 30)
    # an instructor who opens another lead tab (or reloads) finds the class's view there
    (again,) = join(class_app, ("/", f"viz_app_lead_{class_app.port}={room.token}"))
    assert _tools(again).lead and again.wind.settings.alpha == 3.25
    assert again.playback.time_s == 1234 and f2.wind.settings.alpha == 3.25


@pytest.fixture(scope="module")
def plain_app() -> Iterator[App]:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    yield app
    app.stop()


def test_a_link_opens_its_file(plain_app: App) -> None:
    class_app = plain_app
    other = "climb_BAW3AK_LFBO.csv"
    assert other in class_app.library.names()
    (s,) = join(class_app, (f"/view/file={other}&t=30&alpha=1", None))
    assert s.app.flight.path.name == other and s.playback.time_s == 30
    assert s.wind.settings.alpha == 1.0 and _tools(s).refused == []
    tools = _tools(s)
    tools.show_link()
    assert f"file={other}" in str(tools.link.value)
    (plain,) = join(class_app, ("/view/t=30", None))
    _tools(plain).show_link()
    assert "file=" not in str(_tools(plain).link.value)  # the server's own file: no key
    (bad,) = join(class_app, ("/view/file=nowhere.csv&t=31", None))
    assert bad.app is class_app.data and bad.playback.time_s == 31
    assert any("file=nowhere.csv" in e for e in _tools(bad).refused)


def test_followers_open_the_file_of_the_lead(fresh_class: App) -> None:
    room = fresh_class.classroom
    assert room is not None
    lead, follower = join(fresh_class, ("/", f"viz_app_lead_{fresh_class.port}={room.token}"),
                          ("/", None))
    other = "climb_BAW3AK_LFBO.csv"
    new_lead = fresh_class.switch_file(lead.client, other)
    assert new_lead is not None and _tools(new_lead).lead
    cid = follower.client.client_id
    wait_for(lambda: cid in fresh_class.sessions
             and fresh_class.sessions[cid].app.flight.path.name == other, 120)
    assert _tools(fresh_class.sessions[cid]).following()


def test_changed_fields_and_slack() -> None:
    a = ViewState(time_s=1, alpha=1.0, tab="wind")
    assert changed_fields(None, a) == a
    assert changed_fields(a, ViewState(time_s=2, alpha=1.0, tab="wind")) == ViewState(time_s=2)
    assert slack_for(ViewState(playing=False, speed="60×")) == 0.0
    assert slack_for(ViewState(playing=True, speed="60×")) == 180.0


# --- presets ----------------------------------------------------------------------------------


def test_every_shipped_preset_applies_on_sample(class_app: App) -> None:
    presets = load_presets()
    assert len(presets) >= 4
    (s,) = join(class_app, ("/", None))
    tools = _tools(s)
    for title, p in presets.items():
        if p.view.file not in (None, "sample.csv"):
            continue  # opens another file: test_a_preset_on_another_file_opens_it_with_its_note
        with s.lock:
            tools.preset.value = title  # as a user's pick: runs the callback
        assert tools.refused == [], (title, tools.refused)
        # no browser here to report the tab shown: the tab asked for instead
        shown = capture(s, tools.tab.wanted)
        assert all(getattr(shown, k) == v for k, v in p.view.given().items()), title


def test_a_preset_on_another_file_opens_it_with_its_note(plain_app: App) -> None:
    """The reduced-thrust take-off preset opens its file with its note and settings. Its claim,
    read from the segment posterior (no Monte Carlo, so no seed or CPU decides it): under eq. 27
    the recorded A320 lands well above its recorded mass (measured +4.7 t, ±2σ 6.1 t); the
    reduced take-off prior moves it toward the record (+2.1 t) with a wider ±2σ (9.3 t) that
    holds it. (The filter's own answer over seeds: test_mass_takeoff_prior.py.)"""
    title = "Take-off: heavier, or reduced thrust?"
    (s,) = join(plain_app, ("/", None))
    assert not _tools(s).folder._impl.props.expand_by_default  # closed: the tabs start high
    with s.lock:
        _tools(s).preset.value = title
    cid = s.client.client_id
    wait_for(lambda: plain_app.sessions.get(cid) not in (None, s), 120)
    new = plain_app.sessions[cid]
    assert new.app.flight.path.name == "climb_fuelflow_a320.csv"
    assert title in str(_tools(new).note.content) and _tools(new).refused == []
    # the rebuilt tab opens the folder on the note (viser's folder props, as the client gets)
    assert _tools(new).folder._impl.props.expand_by_default
    m = new.mass
    assert (m.settings.particles, m.settings.seed, m.settings.takeoff_eta_floor) == (10000, 1,
                                                                                     None)
    with new.lock:
        m.panel.show_posterior.value = True
    results = []
    for prior in ("eq. 27", "reduced (≥ 75%)"):
        with new.lock:
            m.controls.takeoff_prior.value = prior
        wait_for(lambda: done(new) and m.runner.settings == m.settings
                 and m.runner.posterior is not None, 120)
        post, truth = m.runner.posterior, m.runner.truth
        assert post is not None and truth is not None and truth["mass_kg"] is not None
        results.append((post.mass_kg - truth["mass_kg"], 2 * post.mass_std_kg))
    (err27, band27), (err_red, band_red) = results
    assert err27 > 3000.0 and band27 > 0, results  # heavier than recorded
    assert abs(err_red) < 0.7 * err27 and abs(err_red) <= band_red, results  # nearer, holds it
    assert band_red > 1.3 * band27, results  # wider


@pytest.mark.parametrize("text, says", [
    ("title = 'x'\nview = 'alpha=2'\ncolour = 'red'", "unknown key 'colour'"),
    ("view = 'alpha=2'", "'title'"),
    ("title = 'x'\nview = 'alpha=nan'", "view: alpha=nan"),
    ("title = 'x'\nview = ''", "sets nothing"),
    ("title = 'x\nview = 2", "not TOML"),
])
def test_a_bad_preset_file_says_what_is_wrong(tmp_path: Path, text: str, says: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=r"bad\.toml") as err:
        read_preset(path)
    assert says in str(err.value)
    with pytest.raises(ParameterError):
        load_presets(tmp_path)


def test_presets_folder_adds_and_replaces(tmp_path: Path) -> None:
    (tmp_path / "mine.toml").write_text("title = 'Mine'\nview = 'q=0.05&tab=wind'\n"
                                        "note = 'watch √P'\n", encoding="utf-8")
    presets = load_presets(tmp_path)
    assert presets["Mine"].view == ViewState(q=0.05, tab="wind")
    assert len(presets) == len(load_presets()) + 1
    with pytest.raises(ParameterError, match="not a folder"):
        load_presets(tmp_path / "missing")


@pytest.mark.parametrize("target, says", [
    ("/dev/zero", "is a device, not a regular file"),  # stat() says 0 bytes; endless
    (None, "is a named pipe, not a regular file"),  # a FIFO: must not block
    ("big", "larger than"),
])
def test_a_preset_that_is_not_a_small_regular_file_is_refused(tmp_path: Path,
                                                              target: str | None,
                                                              says: str) -> None:
    path = tmp_path / "evil.toml"
    if target is None:
        os.mkfifo(path)
    elif target == "big":
        path.write_text("title = 'x'\\nview = 'alpha=2'\\nnote = '" + "a" * 70_000 + "'\\n")
    else:
        path.symlink_to(target)
    t = time.monotonic()
    with pytest.raises(ParameterError, match=r"evil\.toml") as err:
        read_preset(path)
    assert says in str(err.value) and time.monotonic() - t < 5
    with pytest.raises(ParameterError, match=says):
        load_presets(tmp_path)
