#!/usr/bin/env python3
"""Writes the walls of the SPH dam-break benchmark (../../../shared/bench/sph-dam-break.md:
DualSPHysics' 01_DamBreak) as ASCII STL into DIR (default: this folder's work/):

  tank.stl       the tank, 1.6 x 0.67 x 0.4 m from the origin, without a lid; its faces'
                 normals point in (to the water)
  obstacle.stl   the "building", 0.12 x 0.12 x 0.45 m from (0.9, 0.24, 0), closed; normals out

Usage: make_geometry.py [DIR]"""
import pathlib
import sys

TANK = ((0.0, 0.0, 0.0), (1.6, 0.67, 0.4))
OBSTACLE = ((0.9, 0.24, 0.0), (1.02, 0.36, 0.45))
# The box's faces as outward-facing quads (counter-clockwise seen from outside) over its corners
# 0..7: bit 0 = x, bit 1 = y, bit 2 = z at the upper end.
FACES = {"bottom": (0, 2, 3, 1), "top": (4, 5, 7, 6), "front": (0, 1, 5, 4), "back": (2, 6, 7, 3), "left": (0, 4, 6, 2), "right": (1, 3, 7, 5)}


def corners(lo, hi):
    return [(hi[0] if k & 1 else lo[0], hi[1] if k & 2 else lo[1], hi[2] if k & 4 else lo[2]) for k in range(8)]


def write_box(path, lo, hi, inward, skip=()):
    c = corners(lo, hi)
    lines = [f"solid {path.stem}"]
    for name, q in FACES.items():
        if name in skip:
            continue
        quad = [c[k] for k in (reversed(q) if inward else q)]
        for tri in ((quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])):
            lines.append("  facet normal 0 0 0\n    outer loop")
            lines += [f"      vertex {v[0]:.9g} {v[1]:.9g} {v[2]:.9g}" for v in tri]
            lines.append("    endloop\n  endfacet")
    lines.append(f"endsolid {path.stem}")
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent / "work"
    out.mkdir(parents=True, exist_ok=True)
    write_box(out / "tank.stl", *TANK, inward=True, skip=("top",))
    write_box(out / "obstacle.stl", *OBSTACLE, inward=False)
