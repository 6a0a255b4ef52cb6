"""Aircraft a person can hit: an invisible sphere around each aircraft in the air and along its
last minute of track; a click on one labels and picks its aircraft."""

from __future__ import annotations

import numpy as np

from tests.viz_app.conftest import connect
from viz_app.scene.geometry import to_scene
from viz_app.scene.hit_targets import HIT_NM, RECENT_S, TRACK_HIT_NM
from viz_app.scene.terminal import AIRCRAFT_NM
from viz_app.server.serve import App


def test_every_aircraft_in_the_air_has_a_large_invisible_target(schiphol_app: App) -> None:
    c, s = connect(schiphol_app)
    try:
        t = s.now
        now = s.app.traffic.at(t)
        assert len(now.icao24) > 5
        hits = s.terminal.hits
        h = s.client.scene.get_handle_by_name("/aircraft_hit")
        assert h is not None and h.opacity == 0.0  # drawn invisible, clickable
        owners = hits.owners
        # one sphere at each aircraft now, then its last minute's positions
        assert list(owners[:len(now.icao24)]) == list(now.icao24)
        assert set(owners) == set(now.icao24) and len(owners) > len(now.icao24)
        scales = np.asarray(h.batched_scales)
        assert (scales[:len(now.icao24)] == HIT_NM).all() and HIT_NM > AIRCRAFT_NM
        assert (scales[len(now.icao24):] == TRACK_HIT_NM).all()
        pos = np.asarray(h.batched_positions)
        np.testing.assert_allclose(pos[:len(now.icao24)],
                                   to_scene(now.east_m, now.north_m, now.alt_ft), atol=1e-4)
        # a track sphere lies where its aircraft was, RECENT_S seconds back
        k = len(now.icao24)
        past = s.app.traffic.at(t - RECENT_S[0])
        j = int(np.flatnonzero(past.icao24 == owners[k])[0])
        np.testing.assert_allclose(pos[k], to_scene(past.east_m[j:j + 1], past.north_m[j:j + 1],
                                                    past.alt_ft[j:j + 1])[0], atol=1e-4)
    finally:
        c.close()


def test_a_click_on_a_track_sphere_labels_and_picks_its_aircraft(schiphol_app: App) -> None:
    c, s = connect(schiphol_app)
    try:
        owners = s.terminal.hits.owners
        k = next(i for i in range(len(owners)) if owners[i] != s.mass.runner.target
                 and i >= len(s.app.traffic.at(s.now).icao24))  # a sphere on a past position
        with s.lock:
            icao = s.terminal.hit(k)
        assert icao == owners[k] and s.mass.runner.target == icao
        label = s.client.scene.get_handle_by_name("/aircraft_picked")
        assert label is not None and icao in label.text and " ft" in label.text
        assert s.terminal.hit(len(owners) + 3) is None and s.terminal.hit(None) is None
    finally:
        c.close()
