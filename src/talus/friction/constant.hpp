#pragma once
// A constant friction coefficient.
#include "talus/core/hd.hpp"
#include "talus/core/vec3.hpp"

namespace talus::friction {

struct Constant {
    Real value = 0.5;
    TALUS_HD Real mu(Real, Real, Real) const { return value; }
};

}  // namespace talus::friction
