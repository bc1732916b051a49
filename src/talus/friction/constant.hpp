#pragma once
// A constant friction coefficient.
#include <string>
#include <string_view>

#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus {

class TableReader;

namespace friction {

/// mu = value [-], for any d, V, sigma.
struct Constant {
    static constexpr std::string_view name = "constant";
    Real value = 0.5;
    TALUS_HD Real mu(Real, Real, Real) const { return value; }
    static Constant from_toml(TableReader& r);  // [[friction_law]] law = "constant": mu
    std::string describe() const;
    /// Calls put(key, value[, unit]) for each parameter as a scenario gives it (scenario.resolved.toml,
    /// and the key reference, which shows the unit of a parameter that has one).
    template <class Put>
    void parameters(Put&& put) const {
        put("mu", value);
    }
};

}  // namespace friction
}  // namespace talus
