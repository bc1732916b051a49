#include "talus/geometry/attitude.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <numbers>

namespace talus::geometry {

namespace {

constexpr double deg = std::numbers::pi / 180;

std::string trim_upper(std::string_view s) {
    std::string out;
    for (std::size_t k = 0; k < s.size(); ++k) {
        const auto c = static_cast<unsigned char>(s[k]);
        if (std::isspace(c)) continue;
        if (c == 0xC2 && k + 1 < s.size() && static_cast<unsigned char>(s[k + 1]) == 0xB0) {
            ++k;
            continue;
        }  // the degree sign
        out += static_cast<char>(std::toupper(c));
    }
    return out;
}

/// A number at the start of s (advances pos); nullopt when there is none.
std::optional<double> number(const std::string& s, std::size_t& pos) {
    const char* begin = s.c_str() + pos;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin) return std::nullopt;
    pos += static_cast<std::size_t>(end - begin);
    return v;
}

/// Unit vector (east, north) of compass letters like "E", "NW", "S".
std::optional<std::pair<double, double>> compass(const std::string& letters) {
    double e = 0, n = 0;
    for (char c : letters) {
        if (c == 'N')
            n += 1;
        else if (c == 'S')
            n -= 1;
        else if (c == 'E')
            e += 1;
        else if (c == 'W')
            e -= 1;
        else
            return std::nullopt;
    }
    if (letters.empty() || letters.size() > 2 || (e == 0 && n == 0)) return std::nullopt;
    return std::pair{e, n};
}

}  // namespace

AttitudeResult parse_strike_dip(std::string_view text) {
    const std::string s = trim_upper(text);
    const auto slash = s.find('/');
    const std::string expected = "expected strike/dip like \"N45E/15E\" (quadrant), \"045/15SE\" or \"045/15\" (azimuth, right-hand rule)";
    if (slash == std::string::npos) return {std::nullopt, fmt::format("\"{}\": no '/'; {}", text, expected)};
    const std::string strike_text = s.substr(0, slash), dip_text = s.substr(slash + 1);
    double strike = 0;
    std::size_t pos = 0;
    if (!strike_text.empty() && (strike_text[0] == 'N' || strike_text[0] == 'S')) {
        // Quadrant: N|S angle E|W.
        pos = 1;
        const auto a = number(strike_text, pos);
        if (!a || pos + 1 != strike_text.size() || (strike_text[pos] != 'E' && strike_text[pos] != 'W') || *a < 0 || *a > 90)
            return {std::nullopt,
                    fmt::format("\"{}\": strike \"{}\" is not a quadrant bearing (N or S, 0-90, E or W); {}", text, strike_text, expected)};
        const bool north = strike_text[0] == 'N', east = strike_text[pos] == 'E';
        strike = north ? (east ? *a : 360 - *a) : (east ? 180 - *a : 180 + *a);
    } else {
        const auto a = number(strike_text, pos);
        if (!a || pos != strike_text.size() || *a < 0 || *a > 360)
            return {std::nullopt,
                    fmt::format("\"{}\": strike \"{}\" is not an azimuth 0-360 or a quadrant bearing; {}", text, strike_text, expected)};
        strike = *a;
    }
    pos = 0;
    const auto dip = number(dip_text, pos);
    if (!dip || *dip < 0 || *dip > 90) return {std::nullopt, fmt::format("\"{}\": dip \"{}\" is not an angle 0-90; {}", text, dip_text, expected)};
    const std::string side = dip_text.substr(pos);
    double dip_direction = std::fmod(strike + 90, 360);  // right-hand rule
    if (!side.empty()) {
        const auto c = compass(side);
        if (!c) return {std::nullopt, fmt::format("\"{}\": \"{}\" is not a compass direction (N, SE, ...); {}", text, side, expected)};
        // Of the two directions normal to the strike, the one on the side the letters name.
        const double a = std::fmod(strike + 90, 360) * deg;
        const double along = std::sin(a) * c->first + std::cos(a) * c->second;
        if (std::fabs(along) < 1e-9)
            return {std::nullopt, fmt::format("\"{}\": dip side {} runs along the strike; expected a side across it", text, side)};
        if (along < 0) dip_direction = std::fmod(strike + 270, 360);
    }
    return {Attitude{dip_direction * deg, *dip * deg}, ""};
}

AttitudeResult parse_dip_direction(std::string_view text) {
    const std::string s = trim_upper(text);
    const auto slash = s.find('/');
    std::size_t p1 = 0, p2 = 0;
    const std::string a = slash == std::string::npos ? s : s.substr(0, slash), b = slash == std::string::npos ? "" : s.substr(slash + 1);
    const auto dd = number(a, p1);
    const auto dip = number(b, p2);
    if (!dd || !dip || p1 != a.size() || p2 != b.size() || *dd < 0 || *dd > 360 || *dip < 0 || *dip > 90)
        return {std::nullopt, fmt::format("\"{}\": expected dip direction/dip in degrees like \"135/15\" (azimuth 0-360 / dip 0-90)", text)};
    return {Attitude{*dd * deg, *dip * deg}, ""};
}

Vec3 plane_normal(const Attitude& a) {
    return {std::sin(a.dip) * std::sin(a.dip_direction), std::sin(a.dip) * std::cos(a.dip_direction), std::cos(a.dip)};
}

}  // namespace talus::geometry
