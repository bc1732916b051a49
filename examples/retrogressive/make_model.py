#!/usr/bin/env python3
"""Writes the retrogressive slope of seed 002 (numpy only): layer rasters and two scenarios.

The slope (seed 002, section 2.4; x toward the road, z up, a 2D profile at y = 0):
  - 125 m long and 65 m high; the natural ground parallels the bedding, which dips 25 deg
    toward the road; the toe was cut at 88 deg, 20 m high, down to the road at z = 5 m;
  - layers below the natural ground (vertical depths): the strongly weathered argillaceous
    sandstone (seed Table 1) 0-8 m, a soft interlayer 8-10 m (the sliding surface, weakened over
    L0 = 6 m behind the face as the seed's calculator assumes), the medium weathered mudstone
    (Table 2) 10-15 m, the medium weathered sandstone (Table 3) 15-25 m, the calcareous sandstone
    (Table 4) below, to the model base at z = 0;
  - a retaining wall at the toe and the road in front of it.

Writes (next to this script):
  layer_<name>_top.asc / _bottom.asc   the layers' bounding surfaces (ESRI ASCII grids, 0.25 m cells);
  weak_<k>.geojson                      the strips of the interlayer's weakened zone (map view);
  face.stl                              the constraint wall on the cut face (removed at release);
  scenario.toml                         coarse: about 6,000 disks, for CI (a few minutes on 2 cores);
  scenario_full.toml                    the seed's resolution: about 110,000 disks.
"""
import math
import pathlib

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
CELL = 0.25
LENGTH, HEIGHT = 125.0, 65.0
DIP, CUT = math.radians(25.0), math.radians(88.0)
ROAD_Z, TOE_X, CUT_HEIGHT = 5.0, 100.0, 20.0
CREST_X = TOE_X - CUT_HEIGHT / math.tan(CUT)
CREST_Z = ROAD_Z + CUT_HEIGHT
L0 = 6.0                  # weakened width behind the face, along the bedding [m] (the seed's)
STRIPS = 3                # the weakened zone in steps
# Layers: name, top and bottom depth below the natural ground [m], seed table (None: ours).
LAYERS = [("L1", 0.0, 8.0), ("interlayer", 8.0, 10.0), ("L2", 10.0, 15.0), ("L3", 15.0, 25.0), ("L4", 25.0, 1e9)]
NX, NY = int(LENGTH / CELL), 3


def natural(x):
    """The natural ground (parallel to the bedding) extended over the whole profile."""
    return CREST_Z + (CREST_X - x) * math.tan(DIP)


def ground(x):
    """The slope as cut: flat top at 65 m, the natural slope, the face, the road."""
    z = np.minimum(natural(x), HEIGHT)
    face = (x > CREST_X) & (x < TOE_X)
    z = np.where(face, ROAD_Z + (TOE_X - x) * math.tan(CUT), z)
    return np.where(x >= TOE_X, ROAD_Z, z)


def write_asc(path, z):
    with open(path, "w") as f:
        f.write(f"ncols {NX}\nnrows {NY}\nxllcorner 0.0\nyllcorner {-NY * CELL / 2}\ncellsize {CELL}\nNODATA_value -9999\n")
        for _ in range(NY):
            f.write(" ".join(f"{v:.4f}" for v in z) + "\n")


def interlayer_at_face():
    """x where the interlayer's top (the sliding surface) meets the face."""
    depth = LAYERS[1][1]
    # natural(x) - depth = ROAD_Z + (TOE_X - x) tan(CUT)
    return (CREST_Z + CREST_X * math.tan(DIP) - depth - ROAD_Z - TOE_X * math.tan(CUT)) / (math.tan(DIP) - math.tan(CUT))


def strip_bounds():
    """The weakened strips' x ranges, nearest the face first: L0 along the bedding in equal steps."""
    xf = interlayer_at_face()
    step = L0 * math.cos(DIP) / STRIPS
    return [(xf - (k + 1) * step, xf + 5.0 if k == 0 else xf - k * step) for k in range(STRIPS)]


def write_strip(path, x0, x1):
    y = NY * CELL
    ring = [[x0, -y], [x1, -y], [x1, y], [x0, y], [x0, -y]]
    path.write_text('{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, '
                    '"geometry": {"type": "Polygon", "coordinates": [' + str(ring) + ']}}]}\n')


def write_face_stl(path):
    """Two triangles on the face plane, 5 cm in front of it, from the road to above the crest."""
    off = 0.05
    nx, nz = math.sin(CUT), math.cos(CUT)  # outward normal of the face (toward +x)
    a = (TOE_X + off * nx, ROAD_Z - 1 + off * nz)
    top = CREST_Z + 2
    b = (TOE_X - (top - ROAD_Z) / math.tan(CUT) + off * nx, top + off * nz)
    y = 2.0
    pts = [(a[0], -y, a[1]), (a[0], y, a[1]), (b[0], y, b[1]), (b[0], -y, b[1])]
    with open(path, "w") as f:
        f.write("solid face\n")
        for tri in ((0, 1, 2), (0, 2, 3)):
            f.write(f"  facet normal {-nx:.6f} 0 {-nz:.6f}\n    outer loop\n")
            for k in tri:
                f.write("      vertex {:.6f} {:.6f} {:.6f}\n".format(*pts[k]))
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid face\n")


x = (np.arange(NX) + 0.5) * CELL
g = ground(x)
for name, top, bottom in LAYERS:
    layer_top = np.minimum(g, natural(x) - top)
    layer_bottom = np.clip(natural(x) - bottom, 0.0, None)
    write_asc(HERE / f"layer_{name}_top.asc", np.maximum(layer_top, 0.0))
    write_asc(HERE / f"layer_{name}_bottom.asc", layer_bottom)
for k, (x0, x1) in enumerate(strip_bounds()):
    write_strip(HERE / f"weak_{k + 1}.geojson", x0, x1)
x_rest = strip_bounds()[-1][0]
write_strip(HERE / "natural.geojson", -5.0, x_rest)
write_face_stl(HERE / "face.stl")
print(f"crest at x = {CREST_X:.2f} m, z = {CREST_Z:.1f} m; sliding surface meets the face at x = {interlayer_at_face():.2f} m; "
      f"weakened strips (x): " + ", ".join(f"{a:.2f}-{b:.2f}" for a, b in strip_bounds()))


# --- Scenarios -------------------------------------------------------------------------------
# Seed Tables 1-4: normal stiffness (read as the effective modulus in GPa, PFC's emod for contacts
# and parallel bonds), friction angle 21 deg, tensile strength and cohesion in MPa ("MP" in the
# seed), density 2600 kg/m3.
TABLES = {"L1": (2.28, 3.0, 3.0), "L2": (2.0, 2.48, 2.4), "L3": (2.0, 35.0, 35.0), "L4": (1.52, 54.0, 54.0)}
FRICTION = math.tan(math.radians(21.0))
# The upper layer is a jointed rock mass: its "equivalent tensile strength" (the seed's S_t, 0.1
# kPa in its calculation) is its joints', not its rock bridges' 3 MPa. Vertical joints (every
# 1 m, 0.5 m at full resolution) with 2 kPa tension and cohesion give it.
JOINT_S = 2.0            # kPa
# The soft interlayer (not tabled in the seed): natural friction 0.6 and bond cohesion 30 kPa,
# weakened toward the face to 0.1 and 1 kPa over L0 (the calculator's linear profiles, in steps).
INTER_FP, INTER_FR, INTER_CP, INTER_CR = 0.6, 0.1, 30.0, 1.0
INTER_MODULUS = 0.01  # GPa, of its bonds: a soft clayey band (they break after mm, not um)
INTER_CONTACT_MODULUS = 1.0  # GPa
# Its disks' contact friction behind L0: a granular band's macro friction after its bonds break
# falls below its contacts' (talus lab --test shear on 100 disks: residual 0.3-0.5 of the normal
# stress at 0.6), so they get 0.9 for a residual near the calculator's f_p = 0.6.
INTER_CONTACT_FP = 0.9


def strip_values(k):
    """Friction and bond strength of weakened strip k (1 nearest the face), at its middle."""
    frac = (k - 0.5) / STRIPS
    return INTER_FR + (INTER_FP - INTER_FR) * frac, INTER_CR + (INTER_CP - INTER_CR) * frac


def scenario(resolution):
    fine, coarse = resolution["fine"], resolution["coarse"]
    settle, release = resolution["settle"], resolution["release"]
    out = [f"""# Seed 002's retrogressive highway slope as a 2D bonded disk model ({resolution['name']}).
# Written by make_model.py: edit that, not this. README.md explains the choices.
[simulation]
dimension = 2
dt_safety = 0.3
seed      = 3

[output]
dir    = "{resolution['dir']}"
every  = "{resolution['every']}"
history_every = "0.05 s"
fields = ["speed"]
""" + ("" if "checkpoint" not in resolution else f"""
# Hours of a run: a checkpoint every {resolution['checkpoint']}; continue with `talus run --resume {resolution['dir']}`
# (or run_example.py --full --resume).
[checkpoint]
every = "{resolution['checkpoint']}"

# The release may end once the slope is at rest (at most settle + bond + release).
[[stop]]
max_speed_below = "0.05 m/s"
after = "{resolution['at_rest_after']} s"
""")]
    inter_groups = ["IL"] + [f"IL_w{k}" for k in range(1, STRIPS + 1)]
    for name, (modulus, _, _) in TABLES.items():
        out.append(f"""[[material]]
name = "{name}"
density = 2600
contact_normal_stiffness = {modulus}e9    # seed Table: the effective modulus x 1 m
friction = {FRICTION:.4f}               # tan 21 deg
local_damping = 0.7                    # PFC's quasi-static default
normal_damping = 0.3                   # and contact dashpots, so rattlers and contact ringing die out
shear_damping = 0.3
""")
    out.append(f"""[[material]]
name = "interlayer"
density = 2600
contact_normal_stiffness = {INTER_CONTACT_MODULUS}e9
friction = {INTER_CONTACT_FP}
local_damping = 0.7
normal_damping = 0.3
shear_damping = 0.3

[[material]]
name = "concrete"
density = 2400
contact_normal_stiffness = 2.28e9
friction = 0.6

[[wall]]
name = "box"
kind = "box"
min = [0, -1, 0]
max = [{LENGTH}, 1, 90]
material = "L4"

# The constraint on the cut face while the slope settles under gravity, unbonded; removed when
# the settled packing is bonded (the seed: "after the constraint wall is removed, gravity is added").
[[wall]]
name = "face"
kind = "mesh"
file = "face.stl"
material = "concrete"

[[body]]
name = "retaining_wall"
material = "concrete"
fixed = true
region = {{ kind = "box", min = [{TOE_X + 1.0}, -0.5, {ROAD_Z}], max = [{TOE_X + 2.2}, 0.5, {ROAD_Z + 3.6}] }}
fill = {{ kind = "lattice", packing = "cubic", radius = 0.3 }}
""")
    # Two dense fills, the upper 15 m and the deep rock, split into layers by zones: a fill
    # of its own would jam in the thin interlayer and in the wedges under the road.
    out.append(f"""[[body]]
name = "upper"
group = "L1"
material = "L1"
region = {{ kind = "between_surfaces", top = "layer_L1_top.asc", bottom = "layer_L2_bottom.asc" }}
fill = {{ kind = "random", radius_min = {fine[0]}, radius_max = {fine[1]}, porosity = 0.2 }}

[[body]]
name = "deep"
group = "L4"
material = "L4"
region = {{ kind = "between_surfaces", top = "layer_L3_top.asc", bottom = "layer_L4_bottom.asc" }}
fill = {{ kind = "random", radius_min = {coarse[0]}, radius_max = {coarse[1]}, porosity = 0.2 }}
""")

    def zone(group, material, layer, of, polygon=None):
        cut = f', polygon = "{polygon}"' if polygon else ""
        return f"""[[zone]]
group = "{group}"
material = "{material}"
of = ["{of}"]
region = {{ kind = "between_surfaces", top = "layer_{layer}_top.asc", bottom = "layer_{layer}_bottom.asc"{cut} }}
"""
    out.append(zone("IL", "interlayer", "interlayer", "L1"))
    for k in range(1, STRIPS + 1):
        out.append(zone(f"IL_w{k}", "interlayer", "interlayer", "IL", f"weak_{k}.geojson"))
    out.append(zone("L2", "L2", "L2", "L1"))
    out.append(zone("L3", "L3", "L3", "L4"))

    def bond(groups, modulus, strength, unit="MPa", angle=21.0):
        g = ", ".join(f'"{x}"' for x in groups)
        return f"""[[bond]]
groups = [{g}]
gap = {0.1 * resolution["interlayer"][0]:.4f}
effective_modulus = "{modulus} GPa"
tensile_strength = "{strength} {unit}"
cohesion = "{strength} {unit}"
friction_angle = "{angle:.2f} deg"
"""
    out.append("# Bonds: the first table that matches a pair makes its bond. The interlayer's strips first.\n")
    for k in range(1, STRIPS + 1):
        mu, c = strip_values(k)
        for other in ["L1", "L2", f"IL_w{k}"] + ([f"IL_w{k + 1}"] if k < STRIPS else ["IL"]):
            out.append(bond([f"IL_w{k}", other] if other != f"IL_w{k}" else [other], INTER_MODULUS, round(c, 3), "kPa", math.degrees(math.atan(mu))))
            out.append(f'[[contact]]\ngroups = ["IL_w{k}", "{other}"]\nfriction = {mu:.4f}\n')
    for other in ["L1", "L2", "IL"]:
        out.append(bond(["IL", other] if other != "IL" else ["IL"], INTER_MODULUS, INTER_CP, "kPa", math.degrees(math.atan(INTER_FP))))
    out.append(bond(["L1"], TABLES["L1"][0], TABLES["L1"][1]))
    out.append(bond(["L2"], TABLES["L2"][0], TABLES["L2"][1]))
    out.append(bond(["L2", "L3"], TABLES["L2"][0], TABLES["L2"][1]))
    out.append(bond(["L3"], TABLES["L3"][0], TABLES["L3"][1]))
    out.append(bond(["L3", "L4"], TABLES["L3"][0], TABLES["L3"][1]))
    out.append(bond(["L4"], TABLES["L4"][0], TABLES["L4"][1]))
    out.append(f"""[[joint_set]]
name = "L1_joints"
dip_direction = "090/90"      # vertical planes across the profile
origin = [{interlayer_at_face():.3f}, 0, 0]
spacing = {resolution["joints"]}
groups = ["L1"]
tensile_strength = "{JOINT_S} kPa"
cohesion = "{JOINT_S} kPa"
friction_angle = "35 deg"     # rough joints: their shear strength grows with the overburden
normal_stiffness = "1e7 Pa/m" # open and soft: a few kPa then need 0.2 mm, not the rock's 1 um
shear_stiffness = "1e7 Pa/m"

# Settle unbonded behind the face wall to equilibrium (friction 2.5 times higher: unbonded, the
# natural 25 deg slope is steeper than the rock's 21 deg); bond the settled packing, whose bonds
# then carry none of its weight (PFC: "reset the contact forces and re-equilibrate"); release
# the face and count displacements from there.
[[stage]]
name = "settle"
duration = "{settle} s"
ratio_below = 1e-4
min_time = 0.5
friction = 2.5

[[stage]]
name = "bond"
duration = "0.3 s"
install = true

[[stage]]
name = "release"
duration = "{release} s"
remove_walls = ["face"]
reset_displacement = true

[[monitor]]
name = "L1"
target = {{ group = "L1" }}
every = "0.05 s"
""")
    return "\n".join(out)


COARSE = {"name": "coarse, for CI", "dir": "out", "every": "0.5 s", "fine": (0.3, 0.45), "interlayer": (0.15, 0.22), "coarse": (0.6, 0.9), "settle": 6.0, "release": 4.0, "joints": 1.0}
FULL = {"name": "the seed's resolution, about 110,000 disks", "dir": "out_full", "every": "1 s", "fine": (0.08, 0.13), "interlayer": (0.08, 0.13), "coarse": (0.08, 0.13),
        "settle": 6.0, "release": 20.0, "joints": 0.5, "checkpoint": "0.25 s", "at_rest_after": 14.0}
(HERE / "scenario.toml").write_text(scenario(COARSE))
(HERE / "scenario_full.toml").write_text(scenario(FULL))
