#include "talus/scenario/default_scenario.hpp"

namespace talus::scenario {

const char* embedded_scenario_text() {
    return R"toml(# talus embedded default scenario: granular slope collapse.
# A column of rock spheres settles behind a gate; the gate is removed at 0.3 s and the column
# collapses into a slope along a 1.6 m channel. Print it with `talus run --print-default`.
[simulation]
method    = "dem"
dimension = 3
duration  = "2.5 s"
dt        = "auto"
dt_safety = 0.25
gravity   = [0.0, 0.0, -9.81]
seed      = 1

[output]
dir    = "talus_default_out"
every  = "0.1 s"
fields = ["velocity", "displacement", "group", "speed"]

[[material]]
name             = "rock"
density          = "2650 kg/m3"
normal_stiffness = "4e5 N/m"
shear_stiffness  = "2e5 N/m"
friction         = 0.5
restitution      = 0.3
shear_damping    = 0.1
rolling_friction = 0.05

[[material]]
name             = "channel"
density          = 2650
normal_stiffness = "4e5 N/m"
friction         = 0.6
restitution      = 0.3

[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "channel"

[[wall]]
name = "back"
kind = "plane"
point = [0, 0, 0]
normal = [1, 0, 0]
material = "channel"

[[wall]]
name = "left"
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "channel"

[[wall]]
name = "right"
kind = "plane"
point = [0, 0.16, 0]
normal = [0, -1, 0]
material = "channel"

[[wall]]
name = "gate"
kind = "plane"
point = [0.3, 0, 0]
normal = [-1, 0, 0]
material = "channel"
until = "0.3 s"

[[body]]
name     = "column"
group    = "column"
material = "rock"
region   = { kind = "box", min = [0, 0, 0], max = [0.3, 0.16, 0.6] }
fill     = { kind = "lattice", packing = "cubic", radius = 0.01, spacing = 0.022, jitter = 0.001 }

[[monitor]]
name   = "front"
target = { near = [0.29, 0.08, 0.01], group = "column" }
every  = "0.01 s"

[[monitor]]
name   = "column"
target = { group = "column" }
every  = "0.01 s"

[[stop]]
max_speed_below = "0.01 m/s"
after           = "1.0 s"
)toml";
}

}  // namespace talus::scenario
