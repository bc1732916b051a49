#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>
#include <fstream>

#include "talus/core/error.hpp"
#include "test_support.hpp"

using namespace talus;

namespace {

const std::string base = R"(
[simulation]
duration = "1 s"

[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
friction = 0.5

[[particle]]
position = [0, 0, 1]
radius = 0.1
material = "rock"
)";

/// The error messages for a scenario, joined; empty if it parses and builds.
std::string errors_of(const std::string& toml) {
    try {
        auto sc = test::parse(toml);
        scenario::build_simulation(sc, 1);
    } catch (const InputError& e) { return e.what(); }
    return "";
}

}  // namespace

TEST(ScenarioErrors, ValidScenarioHasNone) { EXPECT_EQ(errors_of(base), ""); }

TEST(ScenarioErrors, UnknownKeyGetsSuggestionAndPosition) {
    const std::string e = errors_of(base + "\n[output]\nevrey = \"1 s\"\n");
    EXPECT_NE(e.find("test.toml:"), std::string::npos) << e;
    EXPECT_NE(e.find("output.evrey: unknown key; did you mean \"every\"?"), std::string::npos) << e;
}

TEST(ScenarioErrors, UnknownTableAndWrongType) {
    const std::string e = errors_of(base + "\n[simulaton]\nx = 1\n");
    EXPECT_NE(e.find("unknown table; did you mean \"simulation\"?"), std::string::npos) << e;
    std::string t = base;
    t.replace(t.find("density = 2600"), 14, "density = true");
    const std::string e2 = errors_of(t);
    EXPECT_NE(e2.find("material[0].density: got a boolean; expected a density"), std::string::npos) << e2;
}

TEST(ScenarioErrors, NamesLineAndColumn) {
    std::string t = base;
    t.replace(t.find("radius = 0.1"), 12, "radius = -0.1");
    const std::string e = errors_of(t);
    // [[particle]] radius is on line 13 of `base` (it starts with a newline).
    EXPECT_NE(e.find("test.toml:13:10: particle[0].radius: -0.1 is negative; expected a radius > 0"), std::string::npos) << e;
}

TEST(ScenarioErrors, NonPositivePhysicalValues) {
    for (const auto& [from, to, key] : std::vector<std::tuple<std::string, std::string, std::string>>{
             {"density = 2600", "density = 0", "material[0].density: 0 is zero"},
             {"normal_stiffness = 1e6", "normal_stiffness = -5", "material[0].normal_stiffness: -5 is negative"},
             {"friction = 0.5", "friction = -0.3", "material[0].friction: -0.3 is negative; expected a friction coefficient >= 0"}}) {
        std::string t = base;
        t.replace(t.find(from), from.size(), to);
        const std::string e = errors_of(t);
        EXPECT_NE(e.find(key), std::string::npos) << e;
    }
}

TEST(ScenarioErrors, MissingRequiredKeyAndUnknownMaterial) {
    std::string t = base;
    t.replace(t.find("density = 2600\n"), 15, "");
    EXPECT_NE(errors_of(t).find("material[0].density: missing"), std::string::npos);
    std::string u = base;
    u.replace(u.find("material = \"rock\""), 17, "material = \"rok\"");
    EXPECT_NE(errors_of(u).find("no material named \"rok\"; did you mean \"rock\"?"), std::string::npos);
}

TEST(ScenarioErrors, AnEmptyMaterialNameIsAnErrorNotACrash) {
    // Found by the scenario fuzz (tests/robustness): material = "" passed the check and the
    // build failed with "map::at", exit code 1.
    std::string u = base;
    u.replace(u.find("material = \"rock\""), 17, "material = \"\"");
    EXPECT_NE(errors_of(u).find("test.toml:14:12: particle[0].material: no material named \"\""), std::string::npos) << errors_of(u);
    std::string n = base;
    n.replace(n.find("name = \"rock\""), 13, "name = \"\"");
    EXPECT_NE(errors_of(n).find("material[0].name: is empty; expected a material name"), std::string::npos) << errors_of(n);
    const std::string terrain = base + "[terrain]\nfile = \"" + std::string(TALUS_SOURCE_DIR) + "/data/maunga_whau_10m.asc\"\nmaterial = \"\"\n";
    EXPECT_NE(errors_of(terrain).find("terrain.material: no material named \"\""), std::string::npos) << errors_of(terrain);
}

TEST(ScenarioErrors, UnitsAreChecked) {
    std::string t = base;
    t.replace(t.find("duration = \"1 s\""), 16, "duration = \"1 m\"");
    EXPECT_NE(errors_of(t).find("simulation.duration: \"1 m\": unknown unit \"m\" here; expected a time"), std::string::npos);
}

TEST(ScenarioErrors, MissingMeshFile) {
    const std::string e = errors_of(base + "\n[[wall]]\nkind = \"mesh\"\nfile = \"nowhere.stl\"\nmaterial = \"rock\"\n");
    EXPECT_NE(e.find("wall[0].file: \"nowhere.stl\" does not exist"), std::string::npos) << e;
}

TEST(ScenarioErrors, TimeStepAboveCriticalIsRejected) {
    std::string t = base;
    t.replace(t.find("duration = \"1 s\""), 16, "duration = \"1 s\"\ndt = \"0.1 s\"");
    const std::string e = errors_of(t);
    EXPECT_NE(e.find("simulation.dt: 0.1 s is above the critical time step"), std::string::npos) << e;
    EXPECT_NE(e.find("test.toml:4:6"), std::string::npos) << e;
}

TEST(ScenarioErrors, AllErrorsAreReportedAtOnce) {
    std::string t = base;
    t.replace(t.find("density = 2600"), 14, "density = -1");
    t.replace(t.find("radius = 0.1"), 12, "radius = 0");
    const std::string e = errors_of(t);
    EXPECT_NE(e.find("density"), std::string::npos);
    EXPECT_NE(e.find("radius"), std::string::npos);
}

TEST(ScenarioErrors, RestitutionBecomesDamping) {
    std::string t = base;
    t.replace(t.find("friction = 0.5"), 14, "friction = 0.5\nrestitution = 0.5");
    const auto sc = test::parse(t);
    EXPECT_NEAR(sc.materials[0].normal_damping, 0.2155, 1e-3);
}

TEST(ScenarioBuild, TwoDimensionalBodiesFillTheXZPlane) {
    const std::string t = R"(
[simulation]
dimension = 2
duration = "1 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e6
[[body]]
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [1, 0, 0.5] }
fill = { kind = "lattice", packing = "cubic", radius = 0.05 }
[[body]]
material = "rock"
region = { kind = "box", min = [2, 0, 0], max = [3, 0, 1] }
fill = { kind = "random", radius_min = 0.02, radius_max = 0.03, porosity = 0.6 }
)";
    const auto built = scenario::build_simulation(test::parse(t), 1);
    ASSERT_EQ(built.scene.bodies.size(), 2u);
    EXPECT_EQ(built.scene.bodies[0].particles, 50u);  // 10 x 5 disks
    // Porosity is measured by sampling 200,000 points: 1 sigma = sqrt(p (1 - p) / n) = 0.001.
    EXPECT_NEAR(built.scene.bodies[0].particle_volume / built.scene.bodies[0].region_volume, 3.14159265358979 / 4, 1e-9);
    EXPECT_NEAR(built.scene.bodies[0].porosity, 1 - 3.14159265358979 / 4, 0.005);
    EXPECT_GT(built.scene.bodies[1].particles, 100u);
    EXPECT_NEAR(built.scene.bodies[1].porosity, 0.6, 0.02);
    for (const auto& x : built.solver.particles.position) EXPECT_EQ(x.y, 0);
}

TEST(ScenarioErrors, BondTablesSayWhatIsMissing) {
    const std::string no_strength = base + R"(
[[bond]]
groups = ["particles"]
normal_stiffness = "2e9 Pa/m"
shear_stiffness = "1e9 Pa/m"
tensile_strength = "26 MPa"
)";
    EXPECT_NE(errors_of(no_strength).find("bond[0].shear_strength: missing"), std::string::npos) << errors_of(no_strength);
    const std::string both = base + R"(
[[bond]]
groups = ["particles"]
effective_modulus = "10 GPa"
normal_stiffness = "2e9 Pa/m"
tensile_strength = "26 MPa"
cohesion = "5 kPa"
friction_angle = "38 deg"
)";
    EXPECT_NE(errors_of(both).find("bond[0].effective_modulus: given together with normal_stiffness"), std::string::npos) << errors_of(both);
    const std::string wrong_group = base + R"(
[[bond]]
groups = ["rocks"]
effective_modulus = "10 GPa"
tensile_strength = "26 MPa"
shear_strength = "13 MPa"
)";
    EXPECT_NE(errors_of(wrong_group).find("no group named \"rocks\""), std::string::npos) << errors_of(wrong_group);
    const std::string units = base + R"(
[[bond]]
groups = ["particles"]
normal_stiffness = "2e9 N/m"
shear_stiffness = "1e9 Pa/m"
tensile_strength = "26 MPa"
shear_strength = "13 MPa"
)";
    EXPECT_NE(errors_of(units).find("expected a stiffness per area"), std::string::npos) << errors_of(units);
}

TEST(ScenarioBuild, BondsJoinTouchingNeighboursOfALattice) {
    // A 4 x 4 x 4 cubic lattice of touching spheres: 3 x 4 x 4 x 3 = 144 bonds, none broken.
    const auto built = scenario::build_simulation(test::parse(R"(
[simulation]
duration = "1 s"
[[material]]
name = "rock"
density = 2600
normal_stiffness = 1e8
[[body]]
name = "rock"
material = "rock"
region = { kind = "box", min = [0, 0, 0], max = [0.8, 0.8, 0.8] }
fill = { kind = "lattice", packing = "cubic", radius = 0.1 }
[[bond]]
groups = ["rock"]
effective_modulus = "10 GPa"
stiffness_ratio = 2
tensile_strength = "2 kPa"
cohesion = "5 kPa"
friction_angle = "38 deg"
)"),
                                                  1);
    EXPECT_EQ(built.solver.bonds.size(), 144u);
    const auto sec = dem::ParallelBond::section(built.solver.bond_params[0], 0.1, 0.1, 3);
    EXPECT_DOUBLE_EQ(sec.kn, 1e10 / 0.2);  // PFC: k_n = E / (r_i + r_j)
    EXPECT_DOUBLE_EQ(sec.ks, sec.kn / 2);
    EXPECT_NEAR(built.solver.bond_params[0].shear_friction, std::tan(38 * 3.14159265358979 / 180), 1e-12);
}

TEST(ScenarioErrors, StageTablesSayWhatIsWrong) {
    // A staged run lasts as long as its stages.
    auto e = errors_of(base + "[[stage]]\nduration = 1\n");
    EXPECT_NE(e.find("simulation.duration: is given together with [[stage]] tables"), std::string::npos) << e;
    const std::string staged = std::string(base).replace(base.find("duration = \"1 s\""), 16, "");
    EXPECT_EQ(errors_of(staged + "[[stage]]\nduration = 1\n[[stage]]\nduration = \"2 s\"\nratio_below = 1e-4\n"), "");
    EXPECT_EQ(test::parse(staged + "[[stage]]\nduration = 1\n[[stage]]\nduration = \"2 s\"\n").simulation.duration, 3.0);
    e = errors_of(staged + "[[stage]]\nratio_below = 1e-4\n");
    EXPECT_NE(e.find("stage[0].duration: missing"), std::string::npos) << e;
    e = errors_of(staged + "[[stage]]\nduration = 1\ninstall = true\n");
    EXPECT_NE(e.find("installs bonds and anchors, and the scenario has no [[bond]] or [[anchor]]"), std::string::npos) << e;
    e = errors_of(staged + "[[stage]]\nduration = 1\njoint_friction = 0.1\n");
    EXPECT_NE(e.find("stage[0].joint_friction: is given, and the scenario has no [[joint_set]]"), std::string::npos) << e;
    e = errors_of(staged + "[[stage]]\nduration = 1\ncontacts = [{ groups = [\"particles\", \"bedrok\"], friction = 0.1 }]\n");
    EXPECT_NE(e.find("stage[0].contacts[0].groups: no group named \"bedrok\""), std::string::npos) << e;
    e = errors_of(staged + "[[stage]]\nduration = 1\nanchor_capacity = -0.5\n");
    EXPECT_NE(e.find("stage[0].anchor_capacity"), std::string::npos) << e;
    e = errors_of(staged + "[[stage]]\nname = \"a\"\nduration = 1\n[[stage]]\nname = \"a\"\nduration = 1\n");
    EXPECT_NE(e.find("stage \"a\" is defined twice"), std::string::npos) << e;
}

TEST(ScenarioErrors, FrictionLawUseSaysWhatIsWrong) {
    // [[particle]] without a group is in "particles"; a second particle in "other".
    const std::string two = base + "[[particle]]\nposition = [1, 0, 1]\nradius = 0.1\nmaterial = \"rock\"\ngroup = \"other\"\n";
    const std::string laws = "[[friction_law]]\nname = \"eq8\"\nlaw = \"yigong\"\n[[friction_law]]\nname = \"lucas\"\nlaw = \"velocity_weakening\"\n";
    EXPECT_EQ(errors_of(two + laws + "[[contact]]\ngroups = [\"particles\", \"other\"]\nfriction = \"eq8\"\n"), "");
    auto e = errors_of(two + laws + "[[contact]]\ngroups = [\"particles\", \"other\"]\nfriction = \"eq9\"\n");
    EXPECT_NE(e.find("contact[0].friction: \"eq9\" is not a number or a [[friction_law]] name; did you mean \"eq8\"?"), std::string::npos) << e;
    e = errors_of(two + "[[contact]]\ngroups = [\"particles\", \"other\"]\nfriction = \"eq8\"\n");
    EXPECT_NE(e.find("the scenario defines no [[friction_law]]"), std::string::npos) << e;
    e = errors_of(two + "[[friction_law]]\nlaw = \"yigong\"\nmode = \"contact\"\nmonotonic = true\n");
    EXPECT_NE(e.find("friction_law[0].monotonic: applies to mode = \"particle\" only"), std::string::npos) << e;
    e = errors_of(two + "[[friction_law]]\nlaw = \"yigong\"\nmode = \"grain\"\n");
    EXPECT_NE(e.find("friction_law[0].mode"), std::string::npos) << e;
    // One mu per particle: a group in pairs of two particle-mode laws is refused, with the line.
    e = errors_of(two + laws +
                  "[[contact]]\ngroups = [\"particles\", \"particles\"]\nfriction = \"eq8\"\n"
                  "[[contact]]\ngroups = [\"particles\", \"other\"]\nfriction = \"lucas\"\n");
    EXPECT_NE(e.find("group \"particles\" would use two particle-mode friction laws"), std::string::npos) << e;
    // ... also when a stage would make it so.
    const std::string staged = std::string(two).replace(two.find("duration = \"1 s\""), 16, "");
    e = errors_of(staged + laws +
                  "[[contact]]\ngroups = [\"particles\", \"particles\"]\nfriction = \"eq8\"\n"
                  "[[stage]]\nduration = 1\ncontacts = [{ groups = [\"particles\", \"other\"], friction = \"lucas\" }]\n");
    EXPECT_NE(e.find("would use two particle-mode friction laws"), std::string::npos) << e;
    e = errors_of(staged + laws + "[[stage]]\nduration = 1\ncontacts = [{ groups = [\"particles\", \"other\"], friction = \"nope\" }]\n");
    EXPECT_NE(e.find("stage[0].contacts[0].friction: \"nope\" is not a number or a [[friction_law]] name"), std::string::npos) << e;
}

TEST(ScenarioErrors, StageRemovesWallsByName) {
    // A stage's remove_walls names [[wall]]s; an unknown one is an error listing the walls.
    std::string walls = base + R"(
[[wall]]
name = "floor"
kind = "plane"
point = [0, 0, 0.9]
normal = [0, 0, 1]
material = "rock"
[[stage]]
name = "hold"
duration = "0.2 s"
[[stage]]
name = "drop"
duration = "0.3 s"
remove_walls = ["flor"]
)";
    const std::string duration = "duration = \"1 s\"\n";
    walls.erase(walls.find(duration), duration.size());  // a staged run lasts as long as its stages
    const std::string e = errors_of(walls);
    EXPECT_NE(e.find("stage[1].remove_walls"), std::string::npos) << e;
    EXPECT_NE(e.find("no [[wall]] named \"flor\"; the walls are: floor"), std::string::npos) << e;
    // Removed at the stage start: the sphere resting on the floor falls freely from t = 0.2 s.
    const auto dir = test::temp_dir("remove_walls");
    std::string ok = walls;
    ok.replace(ok.find("\"flor\""), 6, "\"floor\"");
    std::ofstream(dir / "drop.toml") << ok;
    ASSERT_EQ(test::run_cli(fmt::format("-q run {} --out {} --overwrite --no-progress", (dir / "drop.toml").string(), (dir / "out").string()),
                            dir / "log.txt"),
              0)
        << test::read_file(dir / "log.txt");
    const std::string table = test::read_file(dir / "out" / "final_particles.csv");
    const std::string row = table.substr(table.find('\n') + 1);
    const double z = std::stod(row.substr(row.find(',', row.find(',', row.find(',') + 1) + 1) + 1));
    // Resting at z = 1 (on the wall at 0.9), then 0.3 s of free fall: 0.44 m (measured 0.43:
    // the fall starts a few steps of about 1 ms after 0.2 s).
    EXPECT_NEAR(z, 1.0 - 0.5 * 9.81 * 0.3 * 0.3, 0.02);
    EXPECT_LT(z, 0.9);  // and the floor is gone
}

TEST(ScenarioErrors, ContactModelsTakeTheirOwnConstants) {
    std::string hertz = base;
    hertz.replace(hertz.find("normal_stiffness = 1e6"), 22, "contact_model = \"hertz\"\nyoungs_modulus = \"70 GPa\"\npoisson_ratio = 0.25");
    EXPECT_EQ(errors_of(hertz), "");
    // A linear key on a hertz material, a hertz key on a linear one, a missing modulus, a typo'd model.
    std::string both = hertz;
    both.replace(both.find("poisson_ratio = 0.25"), 20, "poisson_ratio = 0.25\nnormal_stiffness = 1e6");
    EXPECT_NE(errors_of(both).find("material[0].normal_stiffness: is for contact_model = \"linear\"; a \"hertz\" material takes youngs_modulus, "
                                   "poisson_ratio"),
              std::string::npos)
        << errors_of(both);
    EXPECT_EQ(errors_of(both).find("unknown"), std::string::npos) << errors_of(both);  // said once, not also as an unknown key
    std::string with_modulus = base;
    with_modulus.replace(with_modulus.find("normal_stiffness = 1e6"), 22, "normal_stiffness = 1e6\nyoungs_modulus = \"70 GPa\"");
    EXPECT_NE(errors_of(with_modulus).find("material[0].youngs_modulus: is for contact_model = \"hertz\""), std::string::npos)
        << errors_of(with_modulus);
    std::string missing = hertz;
    missing.replace(missing.find("\npoisson_ratio = 0.25"), 21, "");
    EXPECT_NE(errors_of(missing).find("material[0].poisson_ratio: missing"), std::string::npos) << errors_of(missing);
    std::string typo = hertz;
    typo.replace(typo.find("\"hertz\""), 7, "\"herz\"");
    EXPECT_NE(errors_of(typo).find("material[0].contact_model"), std::string::npos) << errors_of(typo);
    EXPECT_NE(errors_of(typo).find("hertz"), std::string::npos) << errors_of(typo);  // the choices, or a did-you-mean
    std::string poisson = hertz;
    poisson.replace(poisson.find("0.25"), 4, "0.7");
    EXPECT_NE(errors_of(poisson).find("material[0].poisson_ratio"), std::string::npos) << errors_of(poisson);
}

TEST(ScenarioErrors, MaterialsThatTouchShareAContactModel) {
    const std::string two = base + R"(
[[material]]
name = "glass"
density = 2500
contact_model = "hertz"
youngs_modulus = "60 GPa"
poisson_ratio = 0.23
[[particle]]
position = [0, 0, 2]
radius = 0.1
material = "glass"
)";
    const std::string e = errors_of(two);
    EXPECT_NE(e.find("uses the linear contact model and \"glass\" the hertz one"), std::string::npos) << e;
}

TEST(ScenarioErrors, SlopeNeedsAngleAndAzimuth) {
    // forces.csv's apparent friction needs both: an angle alone has no direction to project on.
    const std::string e = errors_of(base + "\n[output]\nslope_angle = \"24 deg\"\n");
    EXPECT_NE(e.find("test.toml:17:15: output.slope_angle: is given without `slope_azimuth`; expected both"), std::string::npos) << e;
    const std::string e2 = errors_of(base + "\n[output]\nslope_azimuth = \"95 deg\"\nslope_angle = \"24 m\"\n");
    EXPECT_NE(e2.find("output.slope_angle"), std::string::npos) << e2;
    EXPECT_NE(e2.find("expected an angle"), std::string::npos) << e2;
    EXPECT_EQ(errors_of(base + "\n[output]\nslope_azimuth = \"95 deg\"\nslope_angle = \"24 deg\"\nforces_every = \"0.1 s\"\n"), "");
}

TEST(ScenarioErrors, ClumpsAreChecked) {
    const std::string good = "\n[[clump]]\nmaterial = \"rock\"\nmembers = [{ position = [0, 0, 2], radius = 0.2 }, { position = [0.3, 0, 2], radius = 0.2 }]\n";
    EXPECT_EQ(errors_of(base + good), "");
    const std::string none = errors_of(base + "\n[[clump]]\nmaterial = \"rock\"\n");
    EXPECT_NE(none.find("clump[0].members: missing"), std::string::npos) << none;
    const std::string empty = errors_of(base + "\n[[clump]]\nmaterial = \"rock\"\nmembers = []\n");
    EXPECT_NE(empty.find("clump[0].members: a clump needs at least one member sphere"), std::string::npos) << empty;
    const std::string radius =
        errors_of(base + "\n[[clump]]\nmaterial = \"rock\"\nmembers = [{ position = [0, 0, 2], radius = 0.2 }, { position = [0.3, 0, 2], radius = -1 }]\n");
    EXPECT_NE(radius.find("clump[0].members[1].radius"), std::string::npos) << radius;
    EXPECT_NE(radius.find("test.toml:"), std::string::npos) << radius;
    const std::string typo = errors_of(base + "\n[[clump]]\nmaterial = \"rock\"\nmembers = [{ position = [0, 0, 2], radus = 0.2 }]\n");
    EXPECT_NE(typo.find("clump[0].members[0].radus: unknown key; did you mean \"radius\"?"), std::string::npos) << typo;
    const std::string not_table = errors_of(base + "\n[[clump]]\nmaterial = \"rock\"\nmembers = [1, 2]\n");
    EXPECT_NE(not_table.find("clump[0].members[0]: expected a table"), std::string::npos) << not_table;
    const std::string material = errors_of(base + "\n[[clump]]\nmaterial = \"granite\"\nmembers = [{ position = [0, 0, 2], radius = 0.2 }]\n");
    EXPECT_NE(material.find("clump[0].material"), std::string::npos) << material;
    std::string planar = base + good;
    planar.replace(planar.find("duration = \"1 s\""), 16, "duration = \"1 s\"\ndimension = 2");
    const std::string flat = errors_of(planar);
    EXPECT_NE(flat.find("clumps are 3D"), std::string::npos) << flat;
    // A density-scaled stage would run a clump at a time step its true inertia cannot take.
    std::string staged = base + good + "\n[[stage]]\nname = \"settle\"\nduration = 1\ndensity_scaling = 3\n";
    staged.erase(staged.find("duration = \"1 s\"\n"), 17);
    const std::string scaled = errors_of(staged);
    EXPECT_NE(scaled.find("stage[0].density_scaling: density scaling does not scale clumps yet"), std::string::npos) << scaled;
}

TEST(ScenarioErrors, EntrainmentIsChecked) {
    const std::string wall = "\n[[wall]]\nname = \"floor\"\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"rock\"\ngroup = \"ground\"\n";
    const std::string bed = "\n[[particle]]\nposition = [1, 0, 1]\nradius = 0.1\nmaterial = \"rock\"\ngroup = \"colluvium\"\n";
    EXPECT_EQ(errors_of(base + wall + bed + "[entrainment]\nbed = [\"colluvium\"]\n"), "");
    // A bed of no particles: a wall's group.
    const std::string empty = errors_of(base + wall + bed + "[entrainment]\nbed = [\"ground\"]\n");
    EXPECT_NE(empty.find("entrainment.bed: group \"ground\" has no free particle"), std::string::npos) << empty;
    EXPECT_NE(empty.find("test.toml:"), std::string::npos) << empty;
    const std::string unknown = errors_of(base + bed + "[entrainment]\nbed = [\"coluvium\"]\n");
    EXPECT_NE(unknown.find("entrainment.bed"), std::string::npos) << unknown;
    const std::string both = errors_of(base + bed + "[entrainment]\nbed = [\"colluvium\"]\nsource = [\"colluvium\"]\n");
    EXPECT_NE(both.find("entrainment.source: group \"colluvium\" is in both bed and source"), std::string::npos) << both;
    const std::string section = errors_of(base + bed + "[entrainment]\nbed = [\"colluvium\"]\nsection_point = [0, 0, 0]\n");
    EXPECT_NE(section.find("entrainment.section_point: needs `direction`"), std::string::npos) << section;
    const std::string vertical = errors_of(base + bed + "[entrainment]\nbed = [\"colluvium\"]\nsection_point = [0, 0, 0]\ndirection = [0, 0, -1]\n");
    EXPECT_NE(vertical.find("entrainment.direction: is vertical"), std::string::npos) << vertical;
    const std::string typo = errors_of(base + bed + "[entrainment]\nbed = [\"colluvium\"]\nthreshhold = \"1 m\"\n");
    EXPECT_NE(typo.find("entrainment.threshhold: unknown key; did you mean \"threshold\"?"), std::string::npos) << typo;
}
