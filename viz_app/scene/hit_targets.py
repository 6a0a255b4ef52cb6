"""Aircraft a person can click: an invisible sphere around each aircraft in the air and along
its last minute of track, far larger than the mesh (a few pixels at the default zoom).

A click on a sphere names its aircraft (``owner``); the scene then labels that aircraft (its
ICAO address and altitude) and picks it. viser 1.1 reports clicks on scene nodes, not the
pointer hovering over them, so the label follows the click, not the hover.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh
import viser
from numpy.typing import NDArray

from viz_app.scene.geometry import to_scene
from viz_app.scene.traffic import TrafficAt

HIT_NM = 1.5  # radius of the sphere around the aircraft now (NM, scene units)
TRACK_HIT_NM = 1.0  # around its positions of the last minute
RECENT_S = (15.0, 30.0, 45.0, 60.0)  # where the track's spheres sit, seconds back


class HitTargets:
    """The spheres of one scene and the aircraft each belongs to."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        sphere = trimesh.creation.icosphere(subdivisions=1, radius=1.0)
        self._v = np.asarray(sphere.vertices, np.float32)
        self._f = np.asarray(sphere.faces, np.uint32)
        self.owners: NDArray[np.object_] = np.zeros(0, dtype=object)
        self.handle: viser.BatchedMeshHandle | None = None

    def show(self, now: TrafficAt, recent: Sequence[TrafficAt] = ()) -> viser.BatchedMeshHandle:
        """Spheres at ``now``'s aircraft and at the earlier positions in ``recent`` of the
        aircraft in the air now; returns the handle (to bind its click)."""
        live = set(now.icao24.tolist())
        owners, pos, radius = [now.icao24], [to_scene(now.east_m, now.north_m, now.alt_ft)], \
            [np.full(len(now.icao24), HIT_NM)]
        for past in recent:
            keep = np.array([a in live for a in past.icao24.tolist()], dtype=bool)
            if keep.any():
                owners.append(past.icao24[keep])
                pos.append(to_scene(past.east_m[keep], past.north_m[keep], past.alt_ft[keep]))
                radius.append(np.full(int(keep.sum()), TRACK_HIT_NM))
        self.owners = np.concatenate(owners)
        p = np.concatenate(pos).astype(np.float32)
        n = len(p)
        self.handle = self.scene.add_batched_meshes_simple(
            "/aircraft_hit", self._v, self._f, batched_wxyzs=np.tile((1.0, 0, 0, 0), (n, 1)),
            batched_positions=p, batched_scales=np.concatenate(radius).astype(np.float32),
            opacity=0.0, lod="off", cast_shadow=False, receive_shadow=False)
        return self.handle

    def owner(self, index: int | None) -> str | None:
        """The aircraft sphere ``index`` belongs to (None: no such sphere)."""
        if index is None or not 0 <= index < len(self.owners):
            return None
        return str(self.owners[index])
