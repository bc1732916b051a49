#pragma once
// Friction laws: mu as a function of slip distance d [m], slip rate V [m/s] and normal stress
// sigma [Pa]. Each law is a plain struct with mu(d, v, sigma) (TALUS_HD, so the same code runs
// in CUDA kernels); FrictionLaw holds any of them. Every law is defined for all inputs: d, V
// and sigma are taken as magnitudes, and V = 0, sigma = 0, d = 0 give finite values (no NaN).
// Seed 001 (Yigong) fitted its laws with sigma in MPa: the laws convert.
#include <algorithm>
#include <cstdint>
#include <string>
#include <type_traits>
#include <optional>
#include <variant>
#include <vector>

#include "talus/friction/constant.hpp"
#include "talus/friction/mizoguchi.hpp"
#include "talus/friction/slip_weakening.hpp"
#include "talus/friction/velocity_weakening.hpp"

namespace talus::friction {

/// The laws a scenario can name, in one list. A new law is one header (its scenario `name`, a
/// TALUS_HD mu(d, V, sigma), `parameters(put)` for scenario.resolved.toml, and the declarations
/// of from_toml and describe, defined in law.cpp) and one entry here: the scenario's choices and
/// errors, the parser, the resolved file and `talus friction` all read this list, and the hot
/// loops dispatch on the variant's index (with_law), never on a name.
template <class... Laws>
struct LawList {
    using Variant = std::variant<Laws...>;
};
using FrictionLaws = LawList<Constant, Mizoguchi, VelocityWeakening, SlipWeakening>;
using FrictionLaw = FrictionLaws::Variant;

/// f(law) for a default instance of every law of the list, in order.
template <class F>
void for_each_law(F&& f) {
    [&]<class... Laws>(LawList<Laws...>) { (f(Laws{}), ...); }(FrictionLaws{});
}

/// Every name a [[friction_law]]'s `law` may take: the laws' names, then their presets'.
std::vector<std::string> law_names();

/// The law `name` (a law or a preset) read from a [[friction_law]] table; nullopt for a name
/// that is neither (the caller reports it with law_names()).
std::optional<FrictionLaw> law_from_toml(const std::string& name, TableReader& r);

/// A law as contacts use it (docs/friction.md, "How a law is evaluated"):
///   particle: after each step every particle that uses the law gets mu = law(d, V, sigma) from
///             its own displacement d (or path length), speed V and mean normal stress sigma;
///             a contact takes the smaller mu of its two particles (a wall contact the
///             particle's). Seed 001's method.
///   contact:  each contact evaluates the law from its own accumulated slip, slip rate and
///             normal stress whenever it is evaluated.
struct Model {
    enum class Mode : std::uint8_t { particle, contact };
    FrictionLaw law;
    Mode mode = Mode::particle;
    bool monotonic = false;    // particle mode: a particle's mu only ever falls (seed 001's rule)
    bool path_length = false;  // particle mode: d = distance travelled, not displacement from the start
};

inline Real mu(const FrictionLaw& law, Real d, Real v, Real sigma) {
    return std::visit([&](const auto& l) { return l.mu(d, v, sigma); }, law);
}

/// A law's mu(d, V, sigma), as a function object that device code can call too.
struct Evaluate {
    template <class Law, class T>
    TALUS_HD Real operator()(const Law& law, T d, T v, T sigma) const {
        return law.mu(d, v, sigma);
    }
};
/// Seed Eq. 8's form of Mizoguchi (steady_is_constant): mu without the two steady-state
/// exponentials, which are 0 there: the same values, fewer operations.
struct EvaluateSteadyConstant {
    template <class T>
    TALUS_HD Real operator()(const Mizoguchi& law, T d, T v, T sigma) const {
        return law.template mu<true>(d, v, sigma);
    }
};

/// Calls f(law, evaluate) with a copy of the law, its type known, and evaluate(law, d, v, sigma)
/// its mu (Evaluate, or EvaluateSteadyConstant where it applies), for loops over many particles
/// or contacts that vectorize (the copy keeps the law's constants in registers). The inputs may
/// be double or float: with float, Mizoguchi computes in float throughout (twice the lanes per
/// vector).
template <class F>
void with_law(const FrictionLaw& law, F&& f) {
    std::visit(
        [&](const auto& shared_law) {
            const auto local = shared_law;
            using Law = std::decay_t<decltype(local)>;
            if constexpr (std::is_same_v<Law, Mizoguchi>) {
                if (local.steady_is_constant()) return f(local, EvaluateSteadyConstant{});
            }
            f(local, Evaluate{});
        },
        law);
}

/// A preset by name ("yigong": seed 001 Eq. 8; "yigong_full": Eqs. 6 + 7 in Eq. 1). Returns
/// false if there is no preset of that name.
bool preset(const std::string& name, FrictionLaw& out);

/// One line: the law and its constants, in the seed's units.
std::string describe(const FrictionLaw& law);

}  // namespace talus::friction
