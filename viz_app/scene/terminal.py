"""The 3-D terminal area of one browser tab: what is drawn once and what follows the time.

Drawn once (:meth:`TerminalScene.draw_static`): the ground grid with range rings every 10 NM
and their labels, every track below ``TRACK_TOP_FT`` as line segments coloured by altitude
(broken where reports are more than ``TRACK_GAP_S`` apart), the airport marker at the file's
origin, the estimated runways
(:mod:`viz_app.scene.runway`), the own track (magenta) and the mass-estimation target (orange).

Following the time (:meth:`show_traffic`, :meth:`show_wind`): the aircraft meshes at the time,
the wind reports of the last ``REPORT_WINDOW_S`` as arrows at their positions (pointing where the
wind blows to, ``REPORT_NM_PER_MS`` NM per m/s), and the estimated profile as a column of arrows
over the own track's station (or the airport), one per altitude bin, coloured by its 2σ speed
uncertainty, each with a whisker: the radial bar is speed ± 2σ, the arc direction ± 2σ.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trimesh
import viser
from numpy.typing import NDArray

from core import Flight
from core.mass import airports_near
from core.units import NM
from core.wind import OwnTrack, WindEstimate
from viz_app.scene.geometry import KFT_PER_UNIT, altitude_rgb, ramp_rgb, to_scene, yaw_wxyz
from viz_app.scene.hit_targets import HitTargets
from viz_app.scene.runway import Runway
from viz_app.scene.traffic import TrafficAt

ASSET = Path(__file__).resolve().parents[2] / "assets" / "aircraft.glb"
TRACK_GAP_S = 60.0
TRACK_TOP_FT = 15000.0  # the terminal area: en-route overflights are left out
REPORT_WINDOW_S = 60.0
ARROW_NM_PER_MS = 0.25  # profile column
REPORT_NM_PER_MS = 0.08  # reports: shorter, there are many
AIRCRAFT_NM = 1.1  # the mesh is drawn this long (NM): visible at terminal-area scale
UNCERTAIN_MS = 5.0  # 2σ of speed at which a profile arrow is drawn fully red
OWN_RGB = (230, 40, 200)
TARGET_RGB = (255, 140, 0)


def load_aircraft_mesh() -> trimesh.Trimesh:
    if ASSET.exists():
        mesh = trimesh.load(ASSET, force="mesh")
        if isinstance(mesh, trimesh.Trimesh):
            return mesh
    return trimesh.creation.cone(radius=0.2, height=1.0)  # fallback, should not happen


def radius_nm(flight: Flight) -> float:
    """Radius of the drawn area: the 99th percentile distance to the origin, up to 10s of NM."""
    f = flight.frame
    r = np.hypot(f["east_m"].to_numpy(), f["north_m"].to_numpy()) / NM
    return float(min(max(10.0, np.ceil(np.percentile(r, 99) / 10.0) * 10.0), 80.0))


ORIGIN_AIRPORT_NM = 5.0  # an airport this near the file's origin names it


def origin_label(lat: float, lon: float) -> str:
    """The scene's centre: the airport there, or the file's origin when none is that near."""
    near = airports_near(lat, lon, ORIGIN_AIRPORT_NM)
    where = f"file origin {lat:.3f}, {lon:.3f}"
    if near.empty:
        return f"{where}: no airport within {ORIGIN_AIRPORT_NM:.0f} NM"
    return f"airport {near.iloc[0]['icao']} ({where})"


def aim_camera(cam: Any, flight: Flight, close: bool = False) -> None:
    """Point a camera (the server's initial one, or a tab's ``client.camera``) at the file's
    terminal area; ``close``: at the profile column over the station instead."""
    R = min(radius_nm(flight), 40.0)
    if isinstance(cam, viser.CameraHandle):
        cam.up_direction = (0.0, 0.0, 1.0)
    else:
        cam.up = (0.0, 0.0, 1.0)
    if close:
        cam.position, cam.look_at = (-4.0, -14.0, 9.0), (0.0, 0.0, 5.0)
    else:
        cam.position, cam.look_at = (-0.1 * R, -0.55 * R, 0.3 * R), (0.0, 0.0, 2.0)


class TerminalScene:
    """Scene nodes of one tab; ``scene`` is that client's ``client.scene``."""

    def __init__(self, scene: viser.SceneApi, flight: Flight, own: OwnTrack,
                 target: str | None, runways: list[Runway]) -> None:
        self.scene, self.flight, self.own, self.target = scene, flight, own, target
        self.runways = runways
        self.mesh = load_aircraft_mesh()
        self.radius_nm = radius_nm(flight)
        self.station = (float(np.mean(own.east_m)), float(np.mean(own.north_m))) \
            if own.kind == "ground" else (0.0, 0.0)
        # a click on an aircraft calls on_pick(icao24); the aircraft drawn now, for the click
        self.on_pick: Callable[[str], None] | None = None
        self._shown: tuple[NDArray[np.object_], NDArray[np.float32]] = (
            np.zeros(0, dtype=object), np.zeros((0, 3), np.float32))
        self.hits = HitTargets(scene)  # invisible spheres: a target a person can click

    # --- static ------------------------------------------------------------------------------

    def draw_static(self) -> None:
        s = self.scene
        s.set_up_direction("+z")
        R = self.radius_nm
        s.add_grid("/ground/grid", width=2 * R, height=2 * R, plane="xy", cell_size=1.0,
                   section_size=10.0, cell_color=(215, 220, 225), section_color=(150, 160, 170),
                   plane_color=(244, 246, 248), plane_opacity=1.0, shadow_opacity=0.0,
                   position=(0.0, 0.0, -0.02))
        ang = np.linspace(0.0, 2 * np.pi, 97)
        segs = []
        for ring in np.arange(10.0, R + 1e-6, 10.0):
            x, y = ring * np.cos(ang), ring * np.sin(ang)
            p = np.stack([x, y, np.zeros_like(x)], -1)
            segs.append(np.stack([p[:-1], p[1:]], 1))
            s.add_label(f"/ground/scale/{int(ring)}nm", f"{int(ring)} NM",
                        position=(0.0, -ring, 0.0), font_screen_scale=0.8)
        s.add_line_segments("/ground/rings", np.concatenate(segs).astype(np.float32),
                            (120, 130, 140), thickness=1.5, thickness_units="screen")
        self._draw_tracks()
        s.add_icosphere("/airport/marker", radius=0.35, color=(40, 40, 40),
                        position=(0.0, 0.0, 0.0))
        s.add_label("/airport/label", origin_label(*self.flight.origin), position=(0.0, 0.0, 0.6),
                    font_screen_scale=0.8)
        for i, rw in enumerate(self.runways):
            p = to_scene(rw.east_m, rw.north_m, [0.0, 0.0])
            s.add_line_segments(f"/airport/runway/{i}", p[None], (60, 60, 60),
                                thickness=0.06, thickness_units="world")
            s.add_label(f"/airport/runway/{i}/label", rw.name, position=tuple(p[1] + [0, 0, 0.1]),
                        font_screen_scale=0.6)
        self._draw_own()

    def _draw_tracks(self) -> None:
        f = self.flight.frame.sort_values(["icao24", "timestamp"], kind="stable")
        f = f[f["altitude"] <= TRACK_TOP_FT]
        pts = to_scene(f["east_m"], f["north_m"], f["altitude"])
        icao = f["icao24"].to_numpy(dtype=object)
        t = f["timestamp"].to_numpy(dtype=float)
        ok = (icao[1:] == icao[:-1]) & (np.diff(t) <= TRACK_GAP_S)
        a, b = np.flatnonzero(ok), np.flatnonzero(ok) + 1
        col = altitude_rgb(f["altitude"].to_numpy())
        self.scene.add_line_segments("/tracks/all", np.stack([pts[a], pts[b]], 1),
                                     np.stack([col[a], col[b]], 1), thickness=1.2,
                                     thickness_units="screen")
        if self.target is not None:
            self._highlight("/tracks/target", self.target, TARGET_RGB, f"target {self.target}")

    def _highlight(self, name: str, icao24: str, rgb: tuple[int, int, int], label: str) -> None:
        tr = self.flight.track(icao24)
        if len(tr) < 2:
            return
        p = to_scene(tr["east_m"], tr["north_m"], tr["altitude"])
        self.scene.add_line_segments(name, np.stack([p[:-1], p[1:]], 1), rgb, thickness=4.0,
                                     thickness_units="screen")
        self.scene.add_label(f"{name}/label", label, position=tuple(p[len(p) // 2]),
                             font_screen_scale=0.8)

    def _draw_own(self) -> None:
        own = self.own
        if own.icao24 is not None and own.alt_ft is not None:
            icao = own.icao24
            self._highlight("/tracks/own", icao, OWN_RGB, f"own track {icao}")
            return
        x, y = self.station[0] / NM, self.station[1] / NM
        top = 10.5
        self.scene.add_line_segments("/own/pole", np.array([[[x, y, 0.0], [x, y, top]]],
                                                           np.float32), OWN_RGB,
                                     thickness=2.0, thickness_units="screen")
        self.scene.add_label("/own/label", "own: " + own.label, position=(x, y, top + 0.3),
                             font_screen_scale=0.8)

    # --- following the time ------------------------------------------------------------------

    def show_traffic(self, now: TrafficAt, recent: Sequence[TrafficAt] = ()) -> int:
        """Meshes of the aircraft in the air at the time (``recent``: where they were in the
        last minute, for the click targets); returns how many."""
        n = len(now.icao24)
        if n == 0:
            for name in ("/aircraft", "/aircraft_hit", "/aircraft_picked"):
                h = self.scene.get_handle_by_name(name)
                if h is not None:
                    h.visible = False
            self._shown = (now.icao24, np.zeros((0, 3), np.float32))
            return 0
        pos = to_scene(now.east_m, now.north_m, now.alt_ft)
        col = altitude_rgb(now.alt_ft)
        scale = np.full(n, AIRCRAFT_NM, dtype=np.float32)
        own_icao = self.own.icao24
        for icao, rgb in ((own_icao, OWN_RGB), (self.target, TARGET_RGB)):
            hit = now.icao24 == icao
            col[hit], scale[hit] = rgb, AIRCRAFT_NM * 1.6
        handle = self.scene.add_batched_meshes_simple(
            "/aircraft", self.mesh.vertices.astype(np.float32),
            self.mesh.faces.astype(np.uint32), batched_wxyzs=yaw_wxyz(now.track_deg),
            batched_positions=pos, batched_scales=scale, batched_colors=col, lod="off",
            cast_shadow=False, receive_shadow=False)
        self._shown = (now.icao24, pos)
        if self.on_pick is not None:
            handle.on_click(self._clicked)
            self.hits.show(now, recent).on_click(self._hit_clicked)
        return n

    def _hit_clicked(self, event: viser.SceneNodePointerEvent[Any]) -> None:
        self.hit(event.instance_index)

    def hit(self, index: int | None) -> str | None:
        """A click on click-target sphere ``index``: label its aircraft, pick it (returns its
        ICAO address; None when the index names no sphere)."""
        icao = self.hits.owner(index)
        icaos, pos = self._shown
        at = np.flatnonzero(icaos == icao)
        if icao is None or not at.size:
            return None
        p = pos[int(at[0])]
        alt_ft = float(p[2]) * 1000.0 * KFT_PER_UNIT
        self.scene.add_label("/aircraft_picked", f"{icao} · {alt_ft:,.0f} ft",
                             position=(float(p[0]), float(p[1]), float(p[2]) + 0.6),
                             font_screen_scale=0.9)
        if self.on_pick is not None:
            self.on_pick(icao)
        return icao

    def picked(self, origin: Sequence[float], direction: Sequence[float],
               index: int | None = None) -> str | None:
        """The aircraft a click ray (scene coordinates) hit: the instance the browser names
        when it lies on the ray, else the one nearest to the ray (within 2 mesh lengths)."""
        icao, pos = self._shown
        if not len(icao):
            return None
        o, d = np.asarray(origin, float), np.asarray(direction, float)
        d = d / max(float(np.linalg.norm(d)), 1e-12)
        rel = pos.astype(float) - o
        along = np.maximum(rel @ d, 0.0)
        miss = np.linalg.norm(rel - along[:, None] * d, axis=1)
        near = 2.0 * AIRCRAFT_NM
        if index is not None and 0 <= index < len(icao) and miss[index] <= near:
            return str(icao[index])
        best = int(np.argmin(miss))
        return str(icao[best]) if miss[best] <= near else None

    def _clicked(self, event: viser.SceneNodePointerEvent[Any]) -> None:
        icao = self.picked(event.ray_origin, event.ray_direction, event.instance_index)
        if icao is not None and self.on_pick is not None:
            self.on_pick(icao)

    def set_target(self, icao24: str | None) -> None:
        """Highlight another mass target (orange track and mesh)."""
        if icao24 == self.target:
            return
        old = self.scene.get_handle_by_name("/tracks/target")
        if old is not None:
            old.remove()
        self.target = icao24
        if icao24 is not None:
            self._highlight("/tracks/target", icao24, TARGET_RGB, f"target {icao24}")

    def show_wind(self, est: WindEstimate | None, t: float) -> None:
        """Reports of the last minute and the profile column at time ``t`` (unix s)."""
        if est is None:
            return
        obs = est.observations
        lo, hi = np.searchsorted(obs.t, [t - REPORT_WINDOW_S, t], side="right")
        s = self.scene
        if hi > lo:
            start = to_scene(obs.east_m[lo:hi], obs.north_m[lo:hi], obs.alt_ft[lo:hi])
            vec = np.stack([obs.u_ms[lo:hi], obs.v_ms[lo:hi],
                            np.zeros(hi - lo)], -1) * REPORT_NM_PER_MS
            s.add_arrows("/wind/reports", np.stack([start, start + vec.astype(np.float32)], 1),
                         altitude_rgb(obs.alt_ft[lo:hi]), shaft_radius=0.04, head_radius=0.1,
                         head_length=0.25)
        else:
            s.add_arrows("/wind/reports", np.zeros((0, 2, 3), np.float32), (0, 0, 0),
                         visible=False)
        k = int(np.clip(np.floor(t - est.t0), 0, est.n_steps - 1))
        prof = est.at_seconds([k])
        self._profile_column(est.bins.altitude_ft, prof.speed_ms[0], prof.speed_var[0],
                             prof.direction_deg[0], prof.direction_var[0])

    def _profile_column(self, alt_ft: NDArray[np.float64], speed: NDArray[np.float64],
                        speed_var: NDArray[np.float64], direction: NDArray[np.float64],
                        direction_var: NDArray[np.float64]) -> None:
        x0, y0 = self.station[0] / NM, self.station[1] / NM
        to = np.radians(direction + 180.0)  # blowing TO
        ux, uy = np.sin(to), np.cos(to)
        base = np.stack([np.full_like(alt_ft, x0), np.full_like(alt_ft, y0), alt_ft / 1000.0], -1)
        tip = base + np.stack([ux, uy, np.zeros_like(ux)], -1) * (speed * ARROW_NM_PER_MS)[:, None]
        sig_s, sig_d = 2 * np.sqrt(speed_var), np.radians(2 * np.sqrt(direction_var))
        col = ramp_rgb(sig_s / UNCERTAIN_MS)
        self.scene.add_arrows("/wind/profile", np.stack([base, tip], 1).astype(np.float32), col,
                              shaft_radius=0.06, head_radius=0.16, head_length=0.35)
        segs = []
        lo_r = np.maximum(speed - sig_s, 0.0) * ARROW_NM_PER_MS
        hi_r = (speed + sig_s) * ARROW_NM_PER_MS
        for j in range(len(alt_ft)):  # radial bar: speed ± 2σ
            segs.append([base[j] + [ux[j] * lo_r[j], uy[j] * lo_r[j], 0],
                         base[j] + [ux[j] * hi_r[j], uy[j] * hi_r[j], 0]])
        th = to[:, None] + np.linspace(-1.0, 1.0, 9)[None, :] * np.minimum(sig_d, np.pi)[:, None]
        r = speed * ARROW_NM_PER_MS
        arc = np.stack([x0 + np.sin(th) * r[:, None], y0 + np.cos(th) * r[:, None],
                        np.broadcast_to(alt_ft[:, None] / 1000.0, th.shape)], -1)
        seg = np.concatenate([np.array(segs), np.stack([arc[:, :-1], arc[:, 1:]], 2).reshape(
            -1, 2, 3)])
        self.scene.add_line_segments("/wind/profile_sigma", seg.astype(np.float32), (30, 30, 30),
                                     thickness=2.0, thickness_units="screen")
