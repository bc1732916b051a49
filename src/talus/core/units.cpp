#include "talus/core/units.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

namespace talus {
namespace {

struct Unit {
    std::string_view symbol;
    Dimension dim;
    double to_si;
};

constexpr double g0 = 9.80665;  // standard gravity, for tonne-force and kilogram-force
constexpr double deg = std::numbers::pi / 180.0;

constexpr std::array units{
    Unit{"m", Dimension::length, 1.0},
    Unit{"km", Dimension::length, 1e3},
    Unit{"cm", Dimension::length, 1e-2},
    Unit{"mm", Dimension::length, 1e-3},
    Unit{"s", Dimension::time, 1.0},
    Unit{"ms", Dimension::time, 1e-3},
    Unit{"us", Dimension::time, 1e-6},
    Unit{"min", Dimension::time, 60.0},
    Unit{"h", Dimension::time, 3600.0},
    Unit{"kg", Dimension::mass, 1.0},
    Unit{"g", Dimension::mass, 1e-3},
    Unit{"t", Dimension::mass, 1e3},
    Unit{"kg/m3", Dimension::density, 1.0},
    Unit{"g/cm3", Dimension::density, 1e3},
    Unit{"t/m3", Dimension::density, 1e3},
    Unit{"N", Dimension::force, 1.0},
    Unit{"kN", Dimension::force, 1e3},
    Unit{"MN", Dimension::force, 1e6},
    Unit{"t", Dimension::force, 1e3 * g0},
    Unit{"kgf", Dimension::force, g0},
    Unit{"tf", Dimension::force, 1e3 * g0},
    Unit{"N/m", Dimension::stiffness, 1.0},
    Unit{"kN/m", Dimension::stiffness, 1e3},
    Unit{"MN/m", Dimension::stiffness, 1e6},
    Unit{"GN/m", Dimension::stiffness, 1e9},
    Unit{"Pa", Dimension::stress, 1.0},
    Unit{"kPa", Dimension::stress, 1e3},
    Unit{"MPa", Dimension::stress, 1e6},
    Unit{"GPa", Dimension::stress, 1e9},
    Unit{"m/s", Dimension::velocity, 1.0},
    Unit{"km/h", Dimension::velocity, 1.0 / 3.6},
    Unit{"cm/s", Dimension::velocity, 1e-2},
    Unit{"mm/s", Dimension::velocity, 1e-3},
    Unit{"m/s2", Dimension::acceleration, 1.0},
    Unit{"g0", Dimension::acceleration, g0},
    Unit{"deg", Dimension::angle, deg},
    Unit{"rad", Dimension::angle, 1.0},
    Unit{"1/s", Dimension::rate, 1.0},
    Unit{"Hz", Dimension::rate, 1.0},
    Unit{"J", Dimension::energy, 1.0},
    Unit{"kJ", Dimension::energy, 1e3},
    Unit{"MJ", Dimension::energy, 1e6},
    Unit{"Pa/m", Dimension::stiffness_per_area, 1.0},
    Unit{"N/m3", Dimension::stiffness_per_area, 1.0},
    Unit{"kPa/m", Dimension::stiffness_per_area, 1e3},
    Unit{"MPa/m", Dimension::stiffness_per_area, 1e6},
    Unit{"GPa/m", Dimension::stiffness_per_area, 1e9},
    Unit{"Pa s", Dimension::viscosity, 1.0},
    Unit{"Pa.s", Dimension::viscosity, 1.0},
    Unit{"mPa s", Dimension::viscosity, 1e-3},
    Unit{"kPa s", Dimension::viscosity, 1e3},
};

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

std::string known_units(Dimension dim) {
    std::string out;
    for (const auto& u : units) {
        if (u.dim != dim) continue;
        if (!out.empty()) out += ", ";
        out += u.symbol;
    }
    return out;
}

}  // namespace

std::string describe(Dimension dim) {
    switch (dim) {
        case Dimension::dimensionless:
            return "a plain number";
        case Dimension::length:
            return "a length like \"2.5 km\" or a number in m";
        case Dimension::time:
            return "a time like \"300 s\" or a number in s";
        case Dimension::mass:
            return "a mass like \"60 t\" or a number in kg";
        case Dimension::density:
            return "a density like \"2600 kg/m3\" or a number in kg/m3";
        case Dimension::force:
            return "a force like \"60 t\" (tonne-force) or \"500 kN\" or a number in N";
        case Dimension::stiffness:
            return "a stiffness like \"1e8 N/m\" or a number in N/m";
        case Dimension::stress:
            return "a stress like \"26 MPa\" or a number in Pa";
        case Dimension::velocity:
            return "a speed like \"0.02 m/s\" or a number in m/s";
        case Dimension::acceleration:
            return "an acceleration like \"9.81 m/s2\" or a number in m/s2";
        case Dimension::angle:
            return "an angle with its unit, like \"15 deg\" or \"0.26 rad\"";
        case Dimension::rate:
            return "a rate like \"825 1/s\" or a number in 1/s";
        case Dimension::energy:
            return "an energy like \"5 kJ\" or a number in J";
        case Dimension::stiffness_per_area:
            return "a stiffness per area like \"2e9 Pa/m\" or a number in Pa/m (N/m3)";
        case Dimension::viscosity:
            return "a viscosity like \"1 mPa s\" or a number in Pa s";
    }
    return "a quantity";
}

bool bare_number_allowed(Dimension dim) { return dim != Dimension::angle; }

QuantityResult parse_quantity(std::string_view text, Dimension dim) {
    std::string_view s = trim(text);
    double number = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), number);
    if (ec != std::errc{} || !std::isfinite(number)) {
        return {std::nullopt, fmt::format("\"{}\" does not start with a number; expected {}", text, describe(dim))};
    }
    const std::string_view symbol = trim(std::string_view(end, static_cast<size_t>(s.data() + s.size() - end)));
    if (symbol.empty()) {
        if (!bare_number_allowed(dim)) { return {std::nullopt, fmt::format("\"{}\" has no unit; expected {}", text, describe(dim))}; }
        return {number, {}};
    }
    for (const auto& u : units) {
        if (u.dim == dim && u.symbol == symbol) return {number * u.to_si, {}};
    }
    if (dim == Dimension::dimensionless) { return {std::nullopt, fmt::format("\"{}\": this quantity has no unit; expected a plain number", text)}; }
    return {std::nullopt, fmt::format("\"{}\": unknown unit \"{}\" here; expected {} (units: {})", text, symbol, describe(dim), known_units(dim))};
}

}  // namespace talus
