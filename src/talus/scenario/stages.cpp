// What stages and strength reduction change in a built scenario: bonds and anchors installed on
// the settled packing, strengths scaled from the scenario's own values, friction laws switched
// by pair of groups, damping and rotation in force.
#include "talus/scenario/build.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <map>
#include <spdlog/spdlog.h>

#include "talus/core/error.hpp"
#include "talus/geometry/cell_list.hpp"

namespace talus::scenario {

namespace {

/// Calls visit(pair index, item) for every class pair whose groups are the item's two groups
/// (either way round), item by item in order, as `groups = ["a", "b"]` tables apply.
template <class Item, class Visit>
void for_group_pairs(const BuiltSimulation& built, const std::vector<Item>& items, Visit&& visit) {
    const auto nc = static_cast<int>(built.class_group.size());
    auto group_of = [&](int cls) -> const std::string& {
        return built.scene.group_names[static_cast<std::size_t>(built.class_group[static_cast<std::size_t>(cls)])];
    };
    for (int a = 0; a < nc; ++a)
        for (int b = 0; b < nc; ++b)
            for (const Item& item : items)
                if ((group_of(a) == item.group_a && group_of(b) == item.group_b) || (group_of(a) == item.group_b && group_of(b) == item.group_a))
                    visit(static_cast<std::size_t>(a * nc + b), item);
}

}  // namespace

std::vector<std::int32_t> friction_models_of_pairs(const BuiltSimulation& built, const Scenario& sc,
                                                   const std::vector<StrengthScaling::Pair>& stage) {
    const auto nc = static_cast<int>(built.class_group.size());
    auto group_of = [&](int cls) -> const std::string& {
        return built.scene.group_names[static_cast<std::size_t>(built.class_group[static_cast<std::size_t>(cls)])];
    };
    std::vector<std::int32_t> out(static_cast<std::size_t>(nc * nc), -1);
    std::vector<int> line(out.size(), 0);  // the table that set the pair's law
    for_group_pairs(built, sc.contacts, [&](std::size_t idx, const ContactSpec& c) {
        if (c.friction_law) {
            out[idx] = c.friction_model;
            line[idx] = c.line;
        } else if (c.friction)
            out[idx] = -1;
    });
    for_group_pairs(built, stage, [&](std::size_t idx, const StrengthScaling::Pair& c) {
        out[idx] = c.friction_model;
        line[idx] = c.line;
    });
    // A particle carries one mu: its class may be in pairs of one particle-mode law only.
    for (int a = 0; a < nc; ++a) {
        std::int32_t own = -1;
        int own_line = 0;
        for (int b = 0; b < nc; ++b) {
            const auto idx = static_cast<std::size_t>(a * nc + b);
            const std::int32_t m = out[idx];
            if (m < 0 || sc.friction_laws[static_cast<std::size_t>(m)].model.mode != friction::Model::Mode::particle) continue;
            if (own >= 0 && own != m)
                throw InputError(Diagnostic{
                    sc.file.string(), line[idx], 1, "contact.friction",
                    fmt::format("group \"{}\" would use two particle-mode friction laws, \"{}\" (line {}) and \"{}\"; a particle carries one mu: "
                                "expected one particle-mode law per group, or mode = \"contact\" for one of them",
                                group_of(a), sc.friction_laws[static_cast<std::size_t>(own)].name, own_line,
                                sc.friction_laws[static_cast<std::size_t>(m)].name)});
            own = m;
            own_line = line[idx];
        }
    }
    return out;
}

void install_bonds_and_anchors(BuiltSimulation& built, const Scenario& sc, bool warn_if_none) {
    dem::Solver& solver = built.solver;
    dem::Particles& P = solver.particles;
    solver.bonds.clear();
    solver.anchors.clear();
    built.installed = true;
    std::map<std::string, int> group_index;
    for (std::size_t g = 0; g < built.scene.group_names.size(); ++g) group_index[built.scene.group_names[g]] = static_cast<int>(g);
    // Bonds: pairs of the groups whose surfaces are within the gap; the first [[bond]] that
    // matches a pair makes it.
    if (!sc.bonds.empty()) {
        Real rmax = 0, gap = 0;
        Vec3 lo = P.position[0], hi = P.position[0];
        for (std::size_t i = 0; i < P.size(); ++i) {
            rmax = std::max(rmax, P.radius[i]);
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], P.position[i][a]);
                hi[a] = std::max(hi[a], P.position[i][a]);
            }
        }
        for (const auto& b : sc.bonds) gap = std::max(gap, b.gap);
        geometry::CellList grid(geometry::grid_for_points(lo, hi, 2 * rmax + gap, P.size(), 3));
        grid.file_points(P.size(), [&](std::size_t i) { return P.position[i]; });
        std::vector<std::array<std::int32_t, 3>> pairs;  // i, j, bond set
        for (std::size_t i = 0; i < P.size(); ++i) {
            const std::string& gi = built.scene.group_names[static_cast<std::size_t>(P.group[i])];
            grid.for_each_near(P.position[i], [&](std::size_t jj) {
                if (jj <= i || (P.body[i] >= 0 && P.body[i] == P.body[jj])) return;  // one clump's members are one rigid body
                const Real surface_gap = norm(P.position[jj] - P.position[i]) - P.radius[i] - P.radius[jj];
                const std::string& gj = built.scene.group_names[static_cast<std::size_t>(P.group[jj])];
                for (std::size_t k = 0; k < sc.bonds.size(); ++k) {
                    const BondSpec& bs = sc.bonds[k];
                    const bool groups_match = (bs.group_a == gi && bs.group_b == gj) || (bs.group_a == gj && bs.group_b == gi);
                    if (!groups_match || surface_gap > bs.gap + 1e-9 * (P.radius[i] + P.radius[jj])) continue;
                    pairs.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(jj), static_cast<std::int32_t>(k)});
                    break;
                }
            });
        }
        std::sort(pairs.begin(), pairs.end());  // in particle order
        // Joint sets: a bond whose particles lie on opposite sides of a plane of the set (the
        // first set that cuts it) takes the joint's properties: the parameter set of its
        // (bond table, joint set) pair.
        auto side = [](const JointSetSpec& js, const Vec3& x) {
            const Real h = dot(js.normal, x - js.origin);
            return js.spacing ? static_cast<std::int64_t>(std::floor(h / *js.spacing)) : static_cast<std::int64_t>(h >= 0);
        };
        for (const auto& q : pairs) {
            dem::Bond bond;
            bond.i = q[0];
            bond.j = q[1];
            bond.params = q[2];
            const auto i = static_cast<std::size_t>(q[0]), j = static_cast<std::size_t>(q[1]);
            for (std::size_t k = 0; k < sc.joint_sets.size(); ++k) {
                const JointSetSpec& js = sc.joint_sets[k];
                auto in_groups = [&](std::size_t p) {
                    const std::string& g = built.scene.group_names[static_cast<std::size_t>(P.group[p])];
                    return js.groups.empty() || std::find(js.groups.begin(), js.groups.end(), g) != js.groups.end();
                };
                if (!in_groups(i) || !in_groups(j) || side(js, P.position[i]) == side(js, P.position[j])) continue;
                bond.params = static_cast<std::int32_t>(sc.bonds.size() + static_cast<std::size_t>(q[2]) * sc.joint_sets.size() + k);
                break;
            }
            solver.bonds.push_back(bond);
        }
        if (solver.bonds.empty() && warn_if_none)
            spdlog::warn("[[bond]]: no pair of particles of the named groups is within the gap; no bonds were made");
    }

    // Anchors: each head on the nearest particle of the group, the tendon running `length`
    // into the ground at the azimuth and inclination; installed without pre-tension.
    for (std::size_t ai = 0; ai < sc.anchors.size(); ++ai) {
        const AnchorSpec& a = sc.anchors[ai];
        const Vec3 dir{std::cos(a.inclination) * std::sin(a.azimuth), std::cos(a.inclination) * std::cos(a.azimuth), -std::sin(a.inclination)};
        const int grp = group_index.count(a.group) ? group_index.at(a.group) : -1;
        for (int row = 0; row < a.rows; ++row)
            for (int k = 0; k < a.count; ++k) {
                const Vec3 head =
                    a.start + (a.count > 1 ? static_cast<Real>(k) / (a.count - 1) : 0.0) * (a.end - a.start) + static_cast<Real>(row) * a.row_offset;
                std::int64_t best = -1;
                Real best_d = std::numeric_limits<Real>::infinity();
                for (std::size_t i = 0; i < P.size(); ++i) {
                    if (P.group[i] != grp) continue;
                    const Real d2 = norm2(P.position[i] - head);
                    if (d2 < best_d) {
                        best_d = d2;
                        best = static_cast<std::int64_t>(i);
                    }
                }
                if (best < 0)
                    throw InputError(
                        sc.locate(fmt::format("anchor[{}].group", ai),
                                  fmt::format("group \"{}\" has no particles to anchor; expected a group of a [[body]] or [[particle]]", a.group)));
                dem::Anchor an;
                an.i = static_cast<std::int32_t>(best);
                an.ground = head + a.length * dir;
                an.rest_length = norm(an.ground - P.position[static_cast<std::size_t>(best)]);
                an.stiffness = a.stiffness;
                an.capacity = a.capacity;
                solver.anchors.push_back(an);
            }
    }

    solver.refresh_bonds();
}

void apply_stage_motion(BuiltSimulation& built, const StageSpec& stage) {
    dem::Solver& solver = built.solver;
    for (std::size_t c = 0; c < solver.classes.size(); ++c)
        solver.classes[c].local_damping = stage.local_damping.value_or(built.base_local_damping[c]);
    solver.settings.rotation_frozen = stage.fix_rotation;
    if (stage.fix_rotation) {
        std::fill(solver.particles.angular_velocity.begin(), solver.particles.angular_velocity.end(), Vec3{});
        for (dem::Clump& c : solver.clumps) c.momentum = Vec3{};
    }
}

void apply_strengths(BuiltSimulation& built, const StrengthScaling& k) {
    dem::Solver& solver = built.solver;
    for (std::size_t idx = 0; idx < solver.contact_table.size(); ++idx) {
        solver.contact_table[idx] = built.base_contact_table[idx];
        solver.contact_table[idx].friction *= k.friction;
    }
    for_group_pairs(built, k.contacts,
                    [&](std::size_t idx, const StrengthScaling::Pair& pair) { solver.contact_table[idx].friction = pair.friction; });
    const std::size_t bond_tables = built.base_bond_params.size();
    for (std::size_t q = 0; q < bond_tables; ++q) {
        dem::ParallelBond::Params p = built.base_bond_params[q];
        p.tensile_strength *= k.bond_strength;
        p.cohesion *= k.bond_strength;
        p.shear_friction *= k.friction;  // tan(phi) / F
        if (p.contact_friction >= 0) p.contact_friction *= k.friction;
        solver.bond_params[q] = p;
    }
    if (k.joint_friction) {
        // Parameter sets after the [[bond]]s' own are the jointed ones (see build_simulation).
        const std::size_t own = built.own_bond_params;
        for (std::size_t q = own; q < bond_tables; ++q) solver.bond_params[q].contact_friction = *k.joint_friction;
    }
    for (std::size_t a = 0; a < solver.anchors.size(); ++a) solver.anchors[a].capacity = built.base_anchor_capacity[a] * k.anchor_capacity;
    solver.refresh_bonds();
    if (!solver.friction_models.empty()) {
        // The scenario's pairs, then the stage's (build_simulation checked every stage's result).
        std::vector<std::int32_t> laws = built.base_friction_model_of_pair;
        for_group_pairs(built, k.contacts, [&](std::size_t idx, const StrengthScaling::Pair& pair) { laws[idx] = pair.friction_model; });
        const bool any = std::any_of(laws.begin(), laws.end(), [](std::int32_t m) { return m >= 0; });
        if (!any) laws.clear();
        if (laws != solver.friction_model_of_pair) {
            solver.friction_model_of_pair = laws;
            solver.refresh_friction();
        }
    }
}

}  // namespace talus::scenario
