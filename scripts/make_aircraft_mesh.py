"""Build the app's low-poly airliner from trimesh primitives: ``assets/aircraft.glb``.

Usage: ``python scripts/make_aircraft_mesh.py [OUT]``. The mesh is the project's own work
(see ``assets/LICENSE-assets.md``). Frame: nose along +x, left wing along +y, up +z; unit
length (nose to tail 1.0), so the app scales it to the view. Colours are ``vertex_colors``
(``face_colors`` would need scipy for the GLB export).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import trimesh

BODY = (235, 238, 242, 255)
WING = (170, 180, 195, 255)
ENGINE = (90, 95, 105, 255)
TAIL = (200, 60, 50, 255)


def _coloured(mesh: trimesh.Trimesh, rgba: tuple[int, int, int, int]) -> trimesh.Trimesh:
    colours = np.tile(rgba, (len(mesh.vertices), 1))
    mesh.visual = trimesh.visual.ColorVisuals(mesh, vertex_colors=colours)
    return mesh


def _along_x(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    return mesh


def _swept_box(extents: tuple[float, float, float], sweep: float, centre: tuple[float, float, float]
               ) -> trimesh.Trimesh:
    """A box whose tip (|y| large) is moved back by ``sweep`` per unit span (a swept wing)."""
    box = trimesh.creation.box(extents=extents)
    v = box.vertices.copy()
    v[:, 0] -= sweep * np.abs(v[:, 1])
    box.vertices = v
    box.apply_translation(centre)
    return box


def airliner() -> trimesh.Trimesh:
    parts = [
        _coloured(_along_x(trimesh.creation.capsule(height=0.82, radius=0.055, count=(8, 12))),
                  BODY),
        _coloured(_swept_box((0.16, 0.95, 0.018), 0.35, (0.02, 0.0, -0.02)), WING),
        _coloured(_swept_box((0.08, 0.36, 0.012), 0.4, (-0.40, 0.0, 0.01)), WING),
        _coloured(trimesh.creation.box(extents=(0.14, 0.012, 0.17)).apply_transform(
            trimesh.transformations.shear_matrix(0.0, [1, 0, 0], [0, 0, 0], [0, 0, 1])
        ).apply_translation((-0.40, 0.0, 0.12)), TAIL),
    ]
    for side in (-1.0, 1.0):
        eng = _along_x(trimesh.creation.cylinder(radius=0.028, height=0.14, sections=10))
        parts.append(_coloured(eng.apply_translation((0.10, side * 0.17, -0.055)), ENGINE))
    mesh = trimesh.util.concatenate(parts)
    fin = mesh.vertices[:, 0] < -0.3  # lean the fin back a little
    mesh.vertices[fin & (mesh.vertices[:, 2] > 0.05), 0] -= 0.05
    return mesh


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path(__file__).resolve().parents[1] / "assets/aircraft.glb"
    mesh = airliner()
    out.write_bytes(trimesh.exchange.gltf.export_glb(trimesh.Scene(mesh)))
    print(f"wrote {out}: {len(mesh.vertices)} vertices, {len(mesh.faces)} faces")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
