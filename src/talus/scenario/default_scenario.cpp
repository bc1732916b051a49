#include "talus/scenario/default_scenario.hpp"

namespace talus::scenario {

const char* embedded_scenario_text() {
    return R"toml(# talus embedded default scenario: a Cidu-like dip-slope slide (seed 000, Table 2), small.
# A bonded slab of 1.5 m rock balls lies on a bedding plane dipping 15 deg, held at its toe by
# 200 ground anchors of 60 t set 20 deg below horizontal into the slope. The anchors' strength
# is reduced by 15, 30 and 50 %, each stage cycled to equilibrium, as the seed did; at 50 % the
# anchors fail and the slab slides 120 m down the bedding and runs up the opposite slope.
# The frame is the bedding's: z normal to it, x down the dip; gravity is tilted by 15 deg.
# Print it with `talus run --print-default`; examples/cidu has the full example on terrain.
[simulation]
dt_safety = 0.2
gravity   = [2.539, 0.0, -9.476]   # 9.81 m/s2, 15 deg from the bedding's normal
seed      = 1

[output]
dir    = "talus_default_out"
every  = "1 s"
fields = ["velocity", "displacement", "group", "speed"]

[[material]]                       # Table 2, rock mass
name             = "rock"
density          = 2600
normal_stiffness = 1.44e11         # N/m per ball; contacts 7.2e10 (springs in series)
shear_stiffness  = 7.2e10
friction         = 0.03            # ball friction (the seed's calibrated value)
normal_damping   = 0.36
shear_damping    = 0.11

[[material]]                       # the bedding and the opposite slope (Table 2 walls: 0.6)
name             = "ground"
density          = 2600
normal_stiffness = 1.44e11
shear_stiffness  = 7.2e10
friction         = 0.6
normal_damping   = 0.36
shear_damping    = 0.11

[[wall]]
name     = "bedding"
kind     = "plane"
point    = [0, 0, 0]
normal   = [0, 0, 1]
material = "ground"

[[wall]]                           # rising 30 deg in the world: 45 deg to the bedding
name     = "opposite_slope"
kind     = "plane"
point    = [180, 0, 0]
normal   = [-0.7071068, 0, 0.7071068]
material = "ground"

[[contact]]                        # the slab slides on the bedding with ball friction
groups   = ["slab", "bedding"]
friction = 0.03

[[body]]
name     = "slab"
material = "rock"
region   = { kind = "box", min = [0, 0, 0], max = [60, 30, 9] }
fill     = { kind = "lattice", packing = "hexagonal", radius = "1.5 m" }

[[bond]]                           # Table 2: parallel bonds (stiffness per area)
groups           = ["slab"]
gap              = "0.1 m"
normal_stiffness = "2e9 Pa/m"
shear_stiffness  = "1e9 Pa/m"
tensile_strength = "26 MPa"
shear_strength   = "13 MPa"

[[joint_set]]                      # Table 2 joints; attitudes in the bedding's frame
name             = "J1"
strike_dip       = "N44E/45E"
spacing          = "25 m"
origin           = [30, 15, 4]
tensile_strength = "0.3 MPa"
shear_strength   = "0.1 MPa"

[[joint_set]]
name             = "J2"
strike_dip       = "N55W/55N"
spacing          = "25 m"
origin           = [34, 15, 4]
tensile_strength = "0.3 MPa"
shear_strength   = "0.1 MPa"

[[anchor]]                         # 8 rows of 25 heads on the toe's top; tendons 35 deg below the bedding
name        = "toe"
group       = "slab"
start       = [58, 1, 9]
end         = [58, 29, 9]
count       = 25
rows        = 8
row_offset  = [-2, 0, 0]
azimuth     = "270 deg"
inclination = "35 deg"
length      = "30 m"
capacity    = "60 t"
stiffness   = "6.7e6 N/m"

[[stage]]                          # gravity comes on at once: anchors 3x as strong take the shock
name            = "seat"
duration        = "5 s"
ratio_below     = 1e-3
min_time        = "1 s"
anchor_capacity = 3

[[stage]]
name        = "anchors 100 %"
duration    = "5 s"
ratio_below = 1e-3
min_time    = "1 s"

[[stage]]
name            = "anchors 85 %"
duration        = "5 s"
ratio_below     = 1e-3
min_time        = "1 s"
anchor_capacity = 0.85

[[stage]]
name            = "anchors 70 %"
duration        = "5 s"
ratio_below     = 1e-3
min_time        = "1 s"
anchor_capacity = 0.70

[[stage]]
name            = "anchors 50 %"
duration        = "5 s"
ratio_below     = 1e-3
min_time        = "1 s"
anchor_capacity = 0.50

[[stage]]
name            = "slide"
duration        = "20 s"
anchor_capacity = 0.50

[[monitor]]
name   = "slab"
target = { group = "slab" }
every  = "0.25 s"
)toml";
}

}  // namespace talus::scenario
