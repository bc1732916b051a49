// Every key a scenario may give, declared once: its type, dimension, bounds, default and
// meaning. The parser reads through these declarations (a key that is read but not declared is
// a programming error, caught by any test that parses), scenario.resolved.toml is written under
// their names, and `talus keys` prints them, as the key reference in docs/scenario.md does
// (tests/unit/test_scenario_keys.cpp checks that the two agree).
#include "talus/scenario/keys.hpp"

#include "talus/dem/contact_models.hpp"
#include "talus/friction/law.hpp"

#include <fmt/format.h>

#include <algorithm>

#include <cctype>
#include <cmath>
#include <stdexcept>
#include <type_traits>

namespace talus::scenario {

namespace {

Key quantity(std::string name, Dimension dim, Bounds bounds, std::optional<double> fallback, std::string meaning, std::string shown = "") {
    Key k;
    k.name = std::move(name);
    k.type = KeyType::quantity;
    k.dimension = dim;
    k.bounds = std::move(bounds);
    k.fallback = fallback;
    k.shown_default = std::move(shown);
    k.meaning = std::move(meaning);
    return k;
}
Key required_quantity(std::string name, Dimension dim, Bounds bounds, std::string meaning) {
    Key k = quantity(std::move(name), dim, std::move(bounds), std::nullopt, std::move(meaning));
    k.required = true;
    return k;
}
Key integer(std::string name, Bounds bounds, std::optional<double> fallback, std::string meaning, std::string shown = "") {
    Key k = quantity(std::move(name), Dimension::dimensionless, std::move(bounds), fallback, std::move(meaning), std::move(shown));
    k.type = KeyType::integer;
    return k;
}
Key flag(std::string name, std::string shown, std::string meaning) {
    Key k;
    k.name = std::move(name);
    k.type = KeyType::boolean;
    k.shown_default = std::move(shown);
    k.meaning = std::move(meaning);
    return k;
}
Key text(std::string name, std::string shown, std::string meaning, bool required = false) {
    Key k;
    k.name = std::move(name);
    k.type = KeyType::string;
    // A default shown as one quoted text is the default: the parser's TableReader::text reads it.
    if (shown.size() >= 2 && shown.front() == '"' && shown.back() == '"' && shown.find('"', 1) == shown.size() - 1)
        k.text_fallback = shown.substr(1, shown.size() - 2);
    k.shown_default = std::move(shown);
    k.meaning = std::move(meaning);
    k.required = required;
    return k;
}
Key pick(std::string name, std::vector<std::string> choices, std::string shown, std::string meaning, bool required = false) {
    Key k = text(std::move(name), std::move(shown), std::move(meaning), required);
    k.type = KeyType::choice;
    k.choices = std::move(choices);
    return k;
}
Key vector(std::string name, Dimension dim, std::string shown, std::string meaning, bool required = false) {
    Key k = text(std::move(name), std::move(shown), std::move(meaning), required);
    k.type = KeyType::vec3;
    k.dimension = dim;
    return k;
}
Key names(std::string name, std::string shown, std::string meaning, bool required = false) {
    Key k = text(std::move(name), std::move(shown), std::move(meaning), required);
    k.type = KeyType::strings;
    return k;
}
Key table(std::string name, std::string meaning, bool required = false) {
    Key k = text(std::move(name), "", std::move(meaning), required);
    k.type = KeyType::table;
    return k;
}
Key any(std::string name, std::string shown, std::string meaning, bool required = false) {
    Key k = text(std::move(name), std::move(shown), std::move(meaning), required);
    k.type = KeyType::other;
    return k;
}

const Bounds friction_bounds = non_negative("a friction coefficient >= 0");
const Bounds ratio_bounds{0.0, 1.0, false, "a damping ratio in [0, 1) (fraction of critical)"};
const Bounds restitution_bounds{0.0, 1.0, true, "a restitution coefficient in (0, 1]"};

/// The friction laws' parameters, keys of [[friction_law]] too: each named once, with the laws
/// that take it (friction/law.hpp's list; docs/friction.md says what they mean).
void law_parameters(KeyList& keys) {
    const std::size_t first = keys.size();
    friction::for_each_law([&]<class Law>(const Law& law) {
        std::string laws(Law::name);
        if constexpr (requires { Law::presets; })
            for (auto p : Law::presets) laws += fmt::format(", {}", p);
        law.parameters([&](std::string_view name, const auto& value, auto&&... unit) {
            auto at = std::find_if(keys.begin() + static_cast<std::ptrdiff_t>(first), keys.end(), [&](const Key& k) { return k.name == name; });
            if (at == keys.end()) {
                // Typed by the default law's value, which is the default shown (presets have their own).
                using V = std::decay_t<decltype(value)>;
                if constexpr (std::is_same_v<V, bool>)
                    keys.push_back(flag(std::string(name), value ? "true" : "false", "a parameter of law = "));
                else if constexpr (std::is_arithmetic_v<V>)
                    keys.push_back(
                        quantity(std::string(name), Dimension::dimensionless, {}, std::nullopt, "a parameter of law = ", fmt::format("{}", value)));
                else
                    keys.push_back(text(std::string(name), fmt::format("\"{}\"", value), "a parameter of law = "));
                at = keys.end() - 1;
            } else {
                at->meaning += ", ";
            }
            at->meaning += laws;
            if constexpr (sizeof...(unit) > 0) at->meaning += fmt::format(" [{}]", unit...);
        });
    });
    for (auto k = keys.begin() + static_cast<std::ptrdiff_t>(first); k != keys.end(); ++k) k->meaning += " (docs/friction.md)";
}

std::vector<KeyTable> declare() {
    using D = Dimension;
    std::vector<KeyTable> t;
    t.push_back(
        {"simulation",
         {
             pick("method", {"dem", "sph"}, "\"dem\"",
                  "the engine: `\"dem\"` (discrete elements) or `\"sph\"` (a continuum of SPH particles, `[sph]`; docs/sph.md)"),
             integer(
                 "dimension", {}, 3,
                 "3, or 2: disks of unit thickness in the x-z plane (mass rho pi r^2, inertia m r^2 / 2; y, and rotation about x and z, are frozen)"),
             required_quantity("duration", D::time, positive("a duration > 0"),
                               "simulated time; not with [[stage]] tables (a staged run lasts as long as its stages)"),
             any("dt", "\"auto\"",
                 "a time step > 0 [s], or `\"auto\"` = `dt_safety` x critical step. A given dt above the critical step is an error"),
             quantity("dt_safety", D::dimensionless, {0.0, 1.0, true, "a safety factor in (0, 1]"}, 0.2,
                      "the auto step's fraction of the critical step"),
             vector("gravity", D::acceleration, "[0, 0, -9.81]", "the acceleration of gravity (z up)"),
             integer("seed", {}, 1, "random fills"),
             integer("threads", {0.0, 4096.0, false, "a thread count >= 0 (0 = all cores)"}, 0,
                     "OpenMP threads, 0 = all cores; `--threads` overrides. Results are bit-identical for the same thread count"),
             integer("max_particles", {1.0, 1e12, false, "a particle count >= 1"}, 5e7,
                     "a scene estimated larger is refused before it is filled (a radius typed 100 times too small asks for a million times the "
                     "particles); raise it for a larger model"),
             quantity("skin", D::length, positive("a neighbour skin > 0"), std::nullopt,
                      "neighbour-list skin; the list is rebuilt when a particle moved more than skin / 2", "0.8 x mean radius"),
             vector("domain_min", D::length, "with a terrain: its box, widened",
                    "DEM: a free particle or clump whose centre leaves the box [domain_min, domain_max] is parked there, at rest and out "
                    "of the results (counted in summary.json `domain`); without a terrain and these keys, no box"),
             vector("domain_max", D::length, "with a terrain: its box, widened", "with `domain_min`"),
         }});
    t.push_back(
        {"sph",
         {
             required_quantity("dx", D::length, positive("a particle spacing > 0"),
                               "the particles' spacing: bodies are filled on a lattice of it, boundaries are made of layers of it"),
             pick("kernel", {"wendland_c2", "cubic_spline"}, "\"wendland_c2\"", "the smoothing kernel (the seed's: Wendland C2)"),
             quantity("h_over_dx", D::dimensionless, {1.0, 3.0, false, "a ratio in [1, 3]"}, 1.35, "smoothing length h / dx (the seed's: 1.35)"),
             quantity("delta", D::dimensionless, {0.0, 1.0, false, "a coefficient in [0, 1]"}, 0.1,
                      "delta-SPH density diffusion (seed 004 Eq. 3, Fourtakas et al.'s psi); 0: none"),
             any("sound_speed", "\"auto\"",
                 "the equation of state's reference sound speed [m/s], or `\"auto\"`: 10 x sqrt(2 g H), the free-fall speed over the scene's "
                 "height H (the largest expected speed); drucker_prager materials' elastic wave speed counts too"),
             quantity("cfl", D::dimensionless, {0.0, 1.0, true, "a Courant number in (0, 1]"}, 0.2, "dt = cfl h / c, c the fastest wave"),
             quantity("artificial_viscosity", D::dimensionless, non_negative("a coefficient >= 0"), 0.1,
                      "Monaghan's alpha (approaching pairs), against oscillations at the scale of the particles"),
             quantity("artificial_stress", D::dimensionless, {0.0, 1.0, false, "a coefficient in [0, 1]"}, 0.3,
                      "Gray et al.'s (2001) epsilon against the tensile instability, drucker_prager materials only; 0: none"),
             pick("boundary", {"no_slip", "free_slip"}, "\"no_slip\"",
                  "boundary particles mirror the material's velocity (`no_slip`, the seed's) or only its normal part (`free_slip`)"),
             pick("boundary_model", {"extrapolated", "dynamic"}, "\"extrapolated\"",
                  "the boundary particles' pressure and stress: extrapolated from the material each step (Adami et al. 2012), or "
                  "`dynamic`, their density by continuity and pressure by the equation of state (Crespo et al. 2007; DualSPHysics' DBC; "
                  "fluids only)"),
             flag("gradient_correction", "true",
                  "correct the kernel gradient so that it is exact for linear fields (Bonet and Lok 1999); `false` as DualSPHysics"),
             pick("equation_of_state", {"tait", "linear"}, "\"tait\"",
                  "the fluids' pressure: Tait's (gamma = 7) or linear, p = c^2 (rho - rho0); drucker_prager has its own stress"),
             integer("boundary_layers", {1.0, 20.0, false, "a layer count >= 1"}, std::nullopt,
                     "layers of boundary particles behind walls and below the terrain", "ceil(2 h / dx): the kernel's support"),
             quantity("periodic_x_min", D::length, {}, std::nullopt,
                      "with `periodic_x_max`: x is periodic over [periodic_x_min, periodic_x_max) (a particle leaving one end comes back at the "
                      "other, and the ends see each other's particles); the length must be at least three kernel supports, best a multiple "
                      "of dx",
                      "none"),
             quantity("periodic_x_max", D::length, {}, std::nullopt, "with `periodic_x_min`", "none"),
             vector("domain_min", D::length, "the scene's box, widened",
                    "particles leaving the box [domain_min, domain_max] are removed (and counted in summary.json)"),
             vector("domain_max", D::length, "the scene's box, widened", "with `domain_min`"),
         }});
    t.push_back(
        {"output",
         {
             text("dir", "\"out\"",
                  "output directory; an existing non-empty one is an error unless `overwrite = true` (or `--overwrite`), and even then only a "
                  "directory talus wrote is replaced (see \"The output directory\")"),
             quantity("every", D::time, positive("an output interval > 0"), std::nullopt,
                      "VTK frame interval; an interval below the time step is raised to it (a frame every step) with a warning", "duration / 20"),
             quantity("history_every", D::time, positive("a history interval > 0"), std::nullopt,
                      "history.csv interval (stop rules are checked at the same times); raised to the time step as `every`", "`every`"),
             quantity("forces_every", D::time, positive("a forces interval > 0"), std::nullopt,
                      "forces.csv interval: each row is the mean force over the interval before it; raised to the time step as `every`",
                      "`history_every`"),
             quantity("slope_angle", D::angle, {0.0, 1.5707963, false, "an angle in [0, 90) deg"}, std::nullopt,
                      "mean slope angle of the path: forces.csv gains the apparent basal friction (seed 004 Eq. 2); with `slope_azimuth`",
                      "none"),
             quantity("slope_azimuth", D::angle, {-6.2831854, 6.2831854, false, "an azimuth in [-360, 360] deg"}, std::nullopt,
                      "the direction the slope falls toward, clockwise from north (+y): \"95 deg\" for the seed's N95E", "none"),
             names("fields", "[]",
                   "extra frame fields besides id, radius, velocity, displacement, group: `angular_velocity`, `force`, `speed`, `path_length`, "
                   "`material`, `friction`, `normal_stress` (these two are always written when the scenario has a `[[friction_law]]`)"),
             flag("frames", "true", "write VTK frames"),
             flag("overwrite", "false", "replace an existing directory that talus wrote"),
         }});
    t.push_back(
        {"checkpoint",
         {
             quantity("every", D::time, positive("a checkpoint interval > 0"), 0, "simulated time between checkpoints; 0: none but the last", "0"),
             integer("keep", {1.0, 1000.0, false, "a count >= 1"}, 2, "how many are kept"),
         }});
    t.push_back({"deposit",
                 {
                     pick("method", {"volume", "surface"}, "\"volume\"",
                          "which map is `deposit_thickness.tif`; the other is `deposit_thickness_surface.tif` / `deposit_thickness_volume.tif`"),
                     quantity("threshold", D::length, non_negative("a thickness >= 0"), std::nullopt,
                              "thickness above which a cell counts as deposit", "mean particle radius"),
                     quantity("porosity", D::dimensionless, {0.0, 1.0, false, "a porosity in [0, 1)"}, std::nullopt, "for the volume method",
                              "the bodies' sampled porosity, by volume"),
                 }});
    t.push_back({"entrainment",
                 {
                     names("bed", "", "the erodible bed's groups (seed 003's colluvium)", true),
                     names("source", "every other group",
                           "the moving mass's groups; by default every group with free particles that is not in `bed`"),
                     quantity("threshold", D::length, positive("a displacement > 0"), std::nullopt,
                              "bed material displaced farther than this is entrained", "2 mean bed radii"),
                     vector("direction", D::dimensionless, "the source's mean velocity",
                            "the direction of travel [x, y, z] (any length) along which thrust and shear are taken, and the section's"),
                     vector("section_point", D::length, "none",
                            "a point at the bed's base: the failure surface is measured in a vertical strip through it along `direction` "
                            "(needs `direction`)"),
                     quantity("section_width", D::length, positive("a width > 0"), std::nullopt, "the strip's width", "4 mean bed radii"),
                     quantity("failed_speed", D::velocity, positive("a speed > 0"), std::nullopt,
                              "bed material faster than this has failed (for the failure surface)", "a tenth of the source's mean speed"),
                 }});
    t.push_back({"terrain",
                 {
                     text("file", "", "any raster GDAL reads (GeoTIFF, ESRI ASCII grid, ...), north-up; a rotated geotransform is an error", true),
                     text("material", "", "the terrain's material (`[[contact]]` can override pairs with `group`)", true),
                     text("group", "\"terrain\"", "the terrain's group"),
                     quantity("cell_size", D::length, positive("a cell size > 0"), std::nullopt,
                              "resample bilinearly to this cell size first. For a raster without georeference (a TIFF or PNG with no geotransform) "
                              "it is the raster's own cell size, with the grid's lower-left corner at x = 0, y = 0; without it such a raster is an "
                              "error (GDAL would report 1 m pixels)",
                              "the raster's"),
                 }});
    t.push_back(
        {"material",
         {
             text("name", "", "the material's name", true),
             required_quantity("density", D::density, positive("a density > 0"), "kg/m3"),
             pick("contact_model", dem::contact_model_names(), "\"linear\"",
                  "`\"linear\"`: constant springs (`normal_stiffness`, PFC's linear model); `\"hertz\"`: Hertz-Mindlin springs that stiffen "
                  "with the overlap, from `youngs_modulus` and `poisson_ratio` (docs/contact-model.md). Materials that touch use the same model"),
             quantity("friction", D::dimensionless, friction_bounds, 0.5, "Coulomb coefficient; a contact takes the smaller of its two materials'"),
             quantity("normal_damping", D::dimensionless, ratio_bounds, std::nullopt, "viscous dashpot as a fraction of critical damping (PFC)", "0"),
             quantity("shear_damping", D::dimensionless, ratio_bounds, std::nullopt, "as `normal_damping`, tangential", "0"),
             quantity("restitution", D::dimensionless, restitution_bounds, std::nullopt,
                      "instead of `normal_damping`: converted with the relation of `normal_damping_mode` (docs/contact-model.md)"),
             quantity("shear_restitution", D::dimensionless, restitution_bounds, std::nullopt, "instead of `shear_damping`"),
             quantity("normal_damping_rate", D::rate, non_negative("a damping rate >= 0 [1/s]"), std::nullopt,
                      "LAMMPS style: gamma [1/s], dashpot = gamma m_eff; cannot be mixed with ratios in one material"),
             quantity("shear_damping_rate", D::rate, non_negative("a damping rate >= 0 [1/s]"), std::nullopt, "as `normal_damping_rate`, tangential"),
             pick("normal_damping_mode", {"full", "no_tension"}, "\"full\"",
                  "`\"full\"`: the total normal force may become attractive; `\"no_tension\"`: it may not"),
             pick("slip_rule", {"pfc", "lammps"}, "`\"pfc\"`; `\"lammps\"` with damping rates",
                  "`\"pfc\"` (spring capped at mu k_n delta, shear dashpot off while sliding) or `\"lammps\"` (spring + dashpot capped at mu F_n, "
                  "history reset)"),
             quantity("local_damping", D::dimensionless, local_damping_bounds(), 0, "PFC local damping alpha"),
             quantity("rolling_friction", D::dimensionless, non_negative("a rolling friction coefficient >= 0"), 0,
                      "rolling resistance coefficient (elastic-plastic spring, Ai et al. 2011); 0 = off"),
             pick("model", {"newtonian", "drucker_prager", "rheological_dp"}, "",
                  "SPH only (required there): `newtonian` (`viscosity`; 0: inviscid), `drucker_prager` (elastoplastic soil, seed 004 Eqs. 6-7: "
                  "`cohesion`, `friction_angle`, `dilatancy_angle`, `youngs_modulus`, `poisson_ratio`), `rheological_dp` (viscoplastic, Eq. 8: "
                  "`cohesion`, `friction_angle`, `regularization`)"),
             quantity("viscosity", D::viscosity, non_negative("a viscosity >= 0"), 0, "SPH newtonian: dynamic viscosity [Pa s]"),
             quantity("cohesion", D::stress, non_negative("a cohesion >= 0"), 0, "SPH drucker_prager, rheological_dp: c"),
             quantity("friction_angle", D::angle, {0.0, 1.5707963, false, "an angle in [0, 90) deg"}, std::nullopt,
                      "SPH drucker_prager, rheological_dp: phi (required)"),
             quantity("dilatancy_angle", D::angle, {0.0, 1.5707963, false, "an angle in [0, 90) deg"}, 0,
                      "SPH drucker_prager: psi (non-associated flow; at most `friction_angle`)"),
             quantity("regularization", D::rate, positive("a rate > 0 [1/s]"), 100,
                      "SPH rheological_dp: m of Eq. 8 [1/s]; the apparent viscosity is capped at the largest the time step resolves"),
             quantity("k0", D::dimensionless, {0.0, 10.0, false, "a ratio in [0, 10]"}, std::nullopt,
                      "SPH drucker_prager: the initial horizontal / vertical stress of the geostatic start", "1 - sin(phi) (Jaky)"),
         }});
    // Each contact model's elastic constants, after `contact_model` (dem/contact_models.hpp's list).
    {
        KeyList& material = t.back().keys;
        auto at = std::find_if(material.begin(), material.end(), [](const Key& k) { return k.name == "contact_model"; }) + 1;
        dem::for_each_contact_model([&](auto model, std::uint8_t) {
            for (Key& k : decltype(model)::material_keys()) at = material.insert(at, std::move(k)) + 1;
        });
    }
    t.push_back({"contact",
                 {
                     names("groups", "", "two groups `[\"a\", \"b\"]` (a group with itself: `[\"a\", \"a\"]`)", true),
                     any("friction", "mixed", "a coefficient >= 0, or the name of a `[[friction_law]]`"),
                     quantity("normal_stiffness", D::stiffness, positive("a contact stiffness > 0"), std::nullopt,
                              "the contact's own value, not in series", "mixed"),
                     quantity("shear_stiffness", D::stiffness, positive("a contact stiffness > 0"), std::nullopt,
                              "the contact's own value, not in series", "mixed"),
                     quantity("normal_damping", D::dimensionless, ratio_bounds, std::nullopt, "a damping ratio", "mixed"),
                     quantity("shear_damping", D::dimensionless, ratio_bounds, std::nullopt, "a damping ratio", "mixed"),
                     quantity("rolling_friction", D::dimensionless, non_negative("a rolling friction >= 0"), std::nullopt,
                              "rolling resistance coefficient", "mixed"),
                 }});
    t.push_back(
        {"friction_law",
         {
             text("name", "law<N>", "what `[[contact]]` and stage `contacts` tables name as their `friction`"),
             pick("law", friction::law_names(), "", "the law (docs/friction.md); its parameters are keys of this table, as listed there", true),
             pick("mode", {"particle", "contact"}, "\"particle\"",
                  "`\"particle\"`: each particle's mu from its displacement, speed and mean normal stress after every step, a contact taking the "
                  "smaller of its two; `\"contact\"`: per contact, from its slip, slip rate and normal stress"),
             flag("monotonic", "false", "particle mode only: mu only falls (the seed's rule)"),
             pick("distance", {"displacement", "path"}, "\"displacement\"",
                  "particle mode only: d is the displacement from the start, or the path length travelled"),
         }});
    law_parameters(t.back().keys);
    t.push_back(
        {"wall",
         {
             pick(
                 "kind", {"plane", "box", "mesh"}, "",
                 "`\"plane\"` (`point`, `normal`), `\"box\"` (`min`, `max`: six inward planes; four in 2D), `\"mesh\"` (`file`: ASCII or binary STL; "
                 "for SPH its faces' normals, by the winding, point to the material)",
                 true),
             text("name", "wall<N>", "for summary.json, `remove_walls` and `[[contact]]`"),
             text("material", "", "walls have their own material (stiffness in series with the particle's)", true),
             text("group", "the name", "for `[[contact]]`"),
             quantity("until", D::time, non_negative("a time >= 0"), std::nullopt,
                      "the wall is removed (with its contact history) at this time, e.g. a gate", "never"),
             vector("point", D::length, "", "plane: a point of the plane"),
             vector("normal", D::dimensionless, "", "plane: its normal, pointing to the particles' side"),
             vector("min", D::length, "", "box: its lower corner"),
             vector("max", D::length, "", "box: its upper corner"),
             text("file", "",
                  "mesh: the STL file; an ASCII file cut short, without `endsolid` or inside a facet, or with no facet, is an error naming the line"),
         }});
    t.push_back({"body",
                 {
                     text("name", "body<N>", "the body's name"),
                     text("group", "the name", "its particles' group"),
                     text("material", "", "its particles' material", true),
                     table("region", "where it is (below)", true),
                     table("fill", "how it is packed (below)", true),
                     vector("velocity", D::velocity, "[0, 0, 0]", "initial velocity"),
                     flag("fixed", "false", "every particle keeps `velocity` and does not spin: a clamp, a base layer, a moving grip"),
                     flag("fix_rotation", "false",
                          "its particles move but never turn (PFC's `ball fix spin` for a group): spheres standing in for angular "
                          "grains that cannot roll"),
                     names("cut_by", "[]",
                           "[[joint_set]] names: the sets' planes cut the body into rigid blocks, each block's particles one clump (3D; "
                           "below)"),
                 }});
    t.push_back({"region",
                 {
                     pick("kind", {"box", "sphere", "between_surfaces", "polygon"}, "", "the region's shape", true),
                     vector("min", D::length, "", "box: lower corner"),
                     vector("max", D::length, "", "box: upper corner"),
                     vector("center", D::length, "", "sphere: centre"),
                     quantity("radius", D::length, positive("a radius > 0"), std::nullopt, "sphere: radius"),
                     text("top", "", "between_surfaces (required), polygon (instead of zmax): the top raster"),
                     text("bottom", "", "between_surfaces (required), polygon (instead of zmin): the floor raster"),
                     text("polygon", "", "between_surfaces: cuts the body in map view"),
                     text("file", "", "polygon: a map-view polygon from any file OGR reads (GeoJSON, Shapefile, GeoPackage)"),
                     quantity("zmin", D::length, {}, std::nullopt, "polygon: its floor"),
                     quantity("zmax", D::length, {}, std::nullopt, "polygon: its top"),
                 }});
    t.push_back(
        {"fill",
         {
             pick("kind", {"lattice", "random", "deposit"}, "", "the packing (below)", true),
             pick("packing", {"cubic", "hexagonal"}, "\"hexagonal\"", "lattice: the sites"),
             quantity("radius", D::length, positive("a radius > 0"), 0,
                      "lattice: the particles' radius (required); random, deposit: radius_min = radius_max", "none"),
             quantity("spacing", D::length, positive("a spacing > 0"), std::nullopt, "lattice, cubic: site spacing, at least the diameter",
                      "2 x radius"),
             quantity("jitter", D::length, non_negative("a jitter >= 0"), 0, "lattice: each coordinate moves by a uniform (2u - 1) jitter"),
             pick("jitter_generator", {"xoshiro", "lcg64"}, "\"xoshiro\"",
                  "lattice: `lcg64` is the benchmark's generator, so talus builds the peer benchmark's exact initial state"),
             integer("jitter_seed", {}, 0, "lattice: the jitter's seed"),
             quantity("radius_min", D::length, positive("a radius > 0"), 0, "random, deposit: radii uniform in [radius_min, radius_max]", "none"),
             quantity("radius_max", D::length, positive("a radius > 0"), 0, "random, deposit", "radius_min"),
             quantity("porosity", D::dimensionless, {0.0, 1.0, true, "a porosity in (0, 1)"}, 0.4, "random: the target porosity"),
             integer("count", {0.0, 1e10, true, "a particle count > 0"}, std::nullopt, "random: this many particles instead of a porosity"),
             vector("gravity", D::acceleration, "the scenario's",
                    "deposit: the rain's gravity (tilt it normal to a slope so the rain stays in the source)"),
             quantity("local_damping", D::dimensionless, local_damping_bounds(), 0.7, "deposit: PFC local damping while it settles"),
             quantity("friction", D::dimensionless, friction_bounds, std::nullopt, "deposit: friction during the fill only", "the material's"),
             quantity("rest_speed", D::velocity, positive("a speed > 0"), 0, "deposit: settled when the fastest particle is below it",
                      "1e-3 sqrt(g d)"),
             quantity("max_time", D::time, positive("a time > 0"), 0, "deposit: the longest the rain settles", "20 free-fall times"),
         }});
    t.push_back({"particle",
                 {
                     vector("position", D::length, "", "its centre", true),
                     required_quantity("radius", D::length, positive("a radius > 0"), "its radius"),
                     text("material", "", "its material", true),
                     text("group", "\"particles\"", "its group"),
                     vector("velocity", D::velocity, "[0, 0, 0]", "initial velocity"),
                     vector("angular_velocity", D::rate, "[0, 0, 0]", "initial spin [rad/s]"),
                     flag("fixed", "false", "keeps its velocity and does not spin"),
                 }});
    t.push_back({"clump",
                 {
                     any("members", "", "`[{ position = [x, y, z], radius = r }, ...]`: the member spheres (overlaps allowed: the mass counts them once)",
                         true),
                     text("material", "", "its material (density, stiffness, friction, local damping)", true),
                     text("group", "\"clumps\"", "its group"),
                     vector("velocity", D::velocity, "[0, 0, 0]", "initial velocity of its centre of mass"),
                 }});
    t.push_back({"clump.members",
                 {
                     vector("position", D::length, "", "the member's centre", true),
                     required_quantity("radius", D::length, positive("a radius > 0"), "its radius"),
                 }});
    t.push_back({"zone",
                 {
                     text("group", "", "the group the particles take (for `[[contact]]`, `[[bond]]`, monitors, outputs)", true),
                     text("material", "unchanged", "the material they take (density, stiffness, friction)"),
                     names("of", "any", "only particles of these groups (bodies' or earlier zones')"),
                     table("region", "any body region (box, sphere, between_surfaces with a polygon, polygon)", true),
                 }});
    t.push_back(
        {"bond",
         {
             names("groups", "", "`[\"g\"]`: bonds within group g; `[\"a\", \"b\"]`: bonds between a and b", true),
             quantity("gap", D::length, non_negative("a gap >= 0"), 0,
                      "pairs whose surfaces are at most this far apart are bonded (0: touching, to 1e-9 of their radii)"),
             quantity("radius_multiplier", D::dimensionless, positive("a radius multiplier > 0"), 1, "bond radius R = multiplier x min(r_i, r_j)"),
             quantity("normal_stiffness", D::stiffness_per_area, positive("a stiffness per area > 0"), std::nullopt,
                      "per area, Pa/m (N/m3), e.g. \"2e9 Pa/m\"; with `shear_stiffness`, or `effective_modulus` instead"),
             quantity("shear_stiffness", D::stiffness_per_area, positive("a stiffness per area > 0"), std::nullopt, "per area, Pa/m"),
             quantity("effective_modulus", D::stress, positive("a modulus > 0"), std::nullopt,
                      "instead: k_n = E / (r_i + r_j), k_s = k_n / stiffness_ratio"),
             quantity("stiffness_ratio", D::dimensionless, positive("a ratio k_n / k_s > 0"), 1, "with `effective_modulus`"),
             required_quantity("tensile_strength", D::stress, positive("a strength > 0"), "e.g. \"26 MPa\""),
             quantity("shear_strength", D::stress, positive("a strength > 0"), std::nullopt,
                      "e.g. \"13 MPa\" (PFC 3's bond strength); or `cohesion` with `friction_angle`"),
             quantity("cohesion", D::stress, positive("a cohesion > 0"), std::nullopt,
                      "shear strength = cohesion + compression x tan(friction_angle) (seed 001: 5 kPa, 38 deg)"),
             quantity("friction_angle", D::angle, {0.0, 1.5707963, false, "an angle in [0, 90) deg"}, std::nullopt, "with `cohesion`", "0"),
         }});
    t.push_back(
        {"joint_set",
         {
             text("name", "joint<N>", "summary.json reports `cut_by_<name>`"),
             text("strike_dip", "",
                  "quadrant `\"N45E/15E\"`, `\"N55W/55N\"` (the dip's side by compass letters), azimuth `\"045/15SE\"`, or `\"045/15\"` (right-hand "
                  "rule: dips 90 deg clockwise of the strike); degree signs allowed"),
             text("dip_direction", "", "instead: dip direction/dip in degrees, `\"135/15\"`"),
             vector("origin", D::length, "[0, 0, 0]", "a point on one plane (x east, y north, z up)"),
             quantity("spacing", D::length, positive("a spacing > 0"), std::nullopt, "planes every `spacing` along the normal", "one plane"),
             names("groups", "all", "only bonds between particles of these groups"),
             quantity("tensile_strength", D::stress, positive("a strength > 0"), std::nullopt,
                      "the joint's bond tensile strength (Cidu: 0.3 MPa)", "required with [[bond]]"),
             quantity("shear_strength", D::stress, positive("a strength > 0"), std::nullopt,
                      "the joint's bond shear strength (Cidu: 0.1 MPa); or `cohesion` with `friction_angle`"),
             quantity("cohesion", D::stress, positive("a cohesion > 0"), std::nullopt, "as for [[bond]]"),
             quantity("friction_angle", D::angle, {0.0, 1.5707963, false, "an angle in [0, 90) deg"}, std::nullopt, "as for [[bond]]", "0"),
             quantity("normal_stiffness", D::stiffness_per_area, positive("a stiffness per area > 0"), std::nullopt, "per area", "the bond's"),
             quantity("shear_stiffness", D::stiffness_per_area, positive("a stiffness per area > 0"), std::nullopt, "per area", "the bond's"),
             quantity("friction", D::dimensionless, friction_bounds, std::nullopt,
                      "the friction coefficient of the contact between two particles across the joint (Cidu: 0.01-0.3), before and after the joint's "
                      "bond breaks",
                      "the pair table's"),
         }});
    t.push_back({"anchor",
                 {
                     text("name", "anchor<N>", "the anchor row's name"),
                     text("group", "", "the sliding mass the heads attach to", true),
                     vector("start", D::length, "", "the first head", true),
                     integer("count", {1.0, 1e6, false, "a count >= 1"}, 1, "heads evenly from start to end"),
                     vector("end", D::length, "start", "the last head (required when count > 1)"),
                     integer("rows", {1.0, 1e6, false, "a count >= 1"}, 1, "further rows"),
                     vector("row_offset", D::length, "", "each row's shift (required when rows > 1)"),
                     required_quantity("azimuth", D::angle, {}, "horizontal direction of the tendon, clockwise from north (\"135 deg\")"),
                     required_quantity("inclination", D::angle, {-1.5707964, 1.5707964, false, "an angle between -90 and 90 deg below horizontal"},
                                       "below horizontal (\"20 deg\"; negative points up)"),
                     required_quantity("length", D::length, positive("a length > 0"), "the tendon's free length"),
                     required_quantity("capacity", D::force, positive("a force > 0"), "it breaks at this tension (\"60 t\" is tonne-force)"),
                     required_quantity("stiffness", D::stiffness, positive("a stiffness > 0"), "axial, N/m"),
                 }});
    t.push_back({"monitor",
                 {
                     text("name", "monitor<N>", "the file is `monitor_<name>.csv` (letters, digits, '_' or '-')"),
                     table("target", "`{ id = N }`, `{ near = [x, y, z], group = \"g\" }` or `{ group = \"g\" }`", true),
                     names("fields", "all", "of `position`, `velocity`, `displacement`, `angular_velocity`, `force`"),
                     quantity("every", D::time, positive("an interval > 0"), 0, "the monitor's interval (raised to the time step when below it)",
                              "`output.history_every`"),
                 }});
    t.push_back({"target",
                 {
                     integer("id", non_negative("a particle id >= 0"), std::nullopt, "a particle id: 0-based in creation order, bodies first"),
                     vector("near", D::length, "", "the particle nearest this point at the start (of `group`, if given)"),
                     text("group", "", "group means, plus `max_speed`; with `near`, where to look"),
                 }});
    t.push_back({"stop",
                 {
                     quantity("max_speed_below", D::velocity, positive("a speed > 0"), std::nullopt,
                              "the fastest particle is slower than this, after `after`"),
                     quantity("ratio_below", D::dimensionless, positive("a ratio > 0, e.g. 1e-3"), std::nullopt,
                              "PFC's equilibrium measure is below this, after `after` (1e-3 to 1e-5 is usual)"),
                     quantity("after", D::time, non_negative("a time >= 0"), 0, "the rules above hold only after this time"),
                     quantity("time", D::time, positive("a time > 0"), std::nullopt, "the run ends at this time"),
                 }});
    t.push_back(
        {"stage",
         {
             text("name", "stage<N>", "the stage's name"),
             required_quantity("duration", D::time, positive("the longest the stage runs, > 0"), "the longest the stage runs"),
             quantity("ratio_below", D::dimensionless, positive("an unbalanced force ratio > 0, e.g. 1e-4"), std::nullopt,
                      "equilibrium: the stage ends early below this ratio, checked every 50 steps after `min_time`"),
             quantity("min_time", D::time, non_negative("a time >= 0"), 0, "with `ratio_below`"),
             flag("install", "false",
                  "make the [[bond]]s and [[anchor]]s at the start of this stage, on the packing as it is then (settled), instead of at build; one "
                  "stage at most. The time step is checked for the new bonds (an auto dt is lowered, a given one that is too large is an error)"),
             flag("reset_displacement", "`install`", "displacements (and path lengths) count from the stage start"),
             names("remove_walls", "[]",
                   "these [[wall]]s (by name) are removed at the stage start, with their contact history, as `until` would: the constraint a settled "
                   "model is released from"),
             quantity("local_damping", D::dimensionless, local_damping_bounds(), std::nullopt,
                      "every particle's local damping in this stage, e.g. 0.7 to cycle to equilibrium and less for a dynamic runout",
                      "each material's"),
             flag("fix_rotation", "false",
                  "no particle turns in this stage (PFC's `ball fix spin`), so an unbonded packing settles on slopes its disks would roll down. "
                  "Whatever the frozen rotations held is released when a later stage frees them: bonds made meanwhile carry those moments then "
                  "(examples/retrogressive/README.md measures it)"),
             quantity("density_scaling", D::dimensionless, Bounds{1.0, 100.0, false, "a factor on dt in [1, 100]"}, std::nullopt,
                      "PFC's density scaling, for a stage that only seeks equilibrium (settling, cycling to a ratio): the stage steps at this "
                      "factor times dt, each particle's inertia raised to what that step needs against its contacts' stiffness (gravity keeps "
                      "the true mass); the next stage without it has the true inertia and dt again (below)",
                      "none"),
             quantity("anchor_capacity", D::dimensionless, non_negative("a factor >= 0 on the anchors' capacity"), 1,
                      "factor on every anchor's capacity"),
             quantity("bond_strength", D::dimensionless, non_negative("a factor >= 0 on the bond strengths"), 1,
                      "factor on every bond's and joint's tensile strength and cohesion / shear strength"),
             quantity("friction", D::dimensionless, non_negative("a factor >= 0 on the friction coefficients"), 1,
                      "factor on every contact friction coefficient (walls too) and on tan(bond friction angle)"),
             quantity("joint_friction", D::dimensionless, friction_bounds, std::nullopt, "the friction coefficient of contacts across joints",
                      "the joints'"),
             quantity("new_contact_friction", D::dimensionless, friction_bounds, std::nullopt,
                      "seed 003's rule for the release: every contact that begins during this stage (a pair or a wall feature that starts to "
                      "touch, or touches again) has this friction coefficient, whatever its pair; contacts touching at the stage start keep "
                      "their pair's (with `friction` and `contacts`) while they touch. Not scaled by `friction`",
                      "none"),
             any("contacts", "[]",
                 "`[{ groups = [\"slab\", \"terrain\"], friction = 0.1 }, ...]`: that friction for the pair (after `friction`); `friction = "
                 "\"NAME\"` switches the pair to that `[[friction_law]]` (a number switches it back)"),
         }});
    t.push_back({"stage.contacts",
                 {
                     names("groups", "", "two groups `[\"a\", \"b\"]`", true),
                     any("friction", "", "a coefficient >= 0, or the name of a `[[friction_law]]`", true),
                 }});
    return t;
}

std::string unit_of(Dimension d) {
    switch (d) {
        case Dimension::dimensionless:
            return "";
        case Dimension::length:
            return "m";
        case Dimension::time:
            return "s";
        case Dimension::mass:
            return "kg";
        case Dimension::density:
            return "kg/m3";
        case Dimension::force:
            return "N";
        case Dimension::stiffness:
            return "N/m";
        case Dimension::stress:
            return "Pa";
        case Dimension::velocity:
            return "m/s";
        case Dimension::acceleration:
            return "m/s2";
        case Dimension::angle:
            return "angle, with its unit";
        case Dimension::rate:
            return "1/s";
        case Dimension::energy:
            return "J";
        case Dimension::stiffness_per_area:
            return "Pa/m";
        case Dimension::viscosity:
            return "Pa s";
    }
    return "";
}

/// What a value must be, for the reference's "value" column.
std::string value_text(const Key& k) {
    switch (k.type) {
        case KeyType::quantity: {
            const std::string unit = unit_of(k.dimension);
            if (!k.bounds.expected.empty())  // with the unit, unless the words already give it
                return unit.empty() || k.bounds.expected.find('[') != std::string::npos ? k.bounds.expected
                                                                                        : fmt::format("{} [{}]", k.bounds.expected, unit);
            return unit.empty() ? "a number" : fmt::format("[{}]", unit);
        }
        case KeyType::integer:
            return k.bounds.expected.empty() ? "an integer" : k.bounds.expected;
        case KeyType::boolean:
            return "true or false";
        case KeyType::string:
            return "a string";
        case KeyType::choice: {
            std::string s;
            for (const auto& c : k.choices) s += (s.empty() ? "" : ", ") + fmt::format("`\"{}\"`", c);
            return s;
        }
        case KeyType::vec3: {
            const std::string unit = unit_of(k.dimension);
            return unit.empty() ? "[x, y, z]" : fmt::format("[x, y, z] [{}]", unit);
        }
        case KeyType::strings:
            return "a list of names";
        case KeyType::table:
            return "a table";
        case KeyType::other:
            return "see meaning";
    }
    return "";
}

}  // namespace

const std::vector<KeyTable>& key_tables() {
    static const std::vector<KeyTable> tables = declare();
    return tables;
}

const KeyList& keys_of(std::string_view table_path) {
    for (const auto& t : key_tables())
        if (t.path == table_path) return t.keys;
    throw std::logic_error(fmt::format("no declared scenario table \"{}\" (scenario/keys.cpp)", table_path));
}

namespace {

void check_table(const toml::table& t, const std::string& path, const std::string& where) {
    const KeyList& keys = keys_of(path);
    for (auto&& [k, v] : t) {
        const std::string name(k.str());
        if (std::none_of(keys.begin(), keys.end(), [&](const Key& key) { return key.name == name; }))
            throw std::logic_error(fmt::format("{}.{} is written but not a declared key of [{}] (scenario/keys.cpp)", where, name, path));
        // Sub-tables are declared by their path (stage.contacts, clump.members) or their own name
        // (region, fill, target).
        const std::string by_path = path + "." + name;
        const bool declared_by_path = std::any_of(key_tables().begin(), key_tables().end(), [&](const KeyTable& other) { return other.path == by_path; });
        const std::string sub = declared_by_path ? by_path : name;
        if (const toml::table* st = v.as_table())
            check_table(*st, sub, where + "." + name);
        else if (const toml::array* a = v.as_array())
            for (const auto& e : *a)
                if (const toml::table* et = e.as_table()) check_table(*et, sub, where + "." + name);
    }
}

}  // namespace

void check_declared(const toml::table& root) {
    for (auto&& [k, v] : root) {
        const std::string name(k.str());
        if (const toml::table* t = v.as_table())
            check_table(*t, name, name);
        else if (const toml::array* a = v.as_array())
            for (const auto& e : *a)
                if (const toml::table* et = e.as_table()) check_table(*et, name, name);
    }
}

std::string shown_default(const Key& k) {
    if (k.required) return "required";
    if (!k.shown_default.empty()) return k.shown_default;
    if (k.fallback) {
        const double v = *k.fallback;
        return v == static_cast<double>(static_cast<long long>(v)) && std::fabs(v) < 1e15 ? fmt::format("{}", static_cast<long long>(v))
                                                                                          : fmt::format("{}", v);
    }
    return "none";
}

std::string key_reference(std::string_view table_path) {
    std::string out = "| key | default | value | meaning |\n|---|---|---|---|\n";
    for (const Key& k : keys_of(table_path)) {
        std::string meaning = k.meaning;
        for (std::size_t at = 0; (at = meaning.find('|', at)) != std::string::npos; at += 2) meaning.replace(at, 1, "\\|");
        // Literal defaults (numbers, strings, lists, booleans) in code type; descriptions as text.
        std::string shown = shown_default(k);
        const bool literal = shown.find('`') == std::string::npos && shown != "required" && shown != "none" &&
                             (shown[0] == '"' || shown[0] == '[' ||
                              ((std::isdigit(static_cast<unsigned char>(shown[0])) || shown[0] == '-' || shown == "true" || shown == "false") &&
                               shown.find(' ') == std::string::npos));
        if (literal) shown = "`" + shown + "`";
        out += fmt::format("| `{}` | {} | {} | {} |\n", k.name, shown, value_text(k), meaning);
    }
    return out;
}

}  // namespace talus::scenario
