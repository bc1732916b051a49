#pragma once
#include <cmath>

#include "talus/core/hd.hpp"

namespace talus {

/// A 3-vector of Reals; plain aggregate so that it is trivially copyable to a device.
struct Vec3 {
    Real x = 0, y = 0, z = 0;

    TALUS_HD Real& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    TALUS_HD Real operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    TALUS_HD Vec3& operator+=(const Vec3& b) {
        x += b.x;
        y += b.y;
        z += b.z;
        return *this;
    }
    TALUS_HD Vec3& operator-=(const Vec3& b) {
        x -= b.x;
        y -= b.y;
        z -= b.z;
        return *this;
    }
    TALUS_HD Vec3& operator*=(Real s) {
        x *= s;
        y *= s;
        z *= s;
        return *this;
    }
};

TALUS_HD inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
TALUS_HD inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
TALUS_HD inline Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
TALUS_HD inline Vec3 operator*(Real s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
TALUS_HD inline Vec3 operator*(const Vec3& a, Real s) { return {s * a.x, s * a.y, s * a.z}; }
TALUS_HD inline Vec3 operator/(const Vec3& a, Real s) { return {a.x / s, a.y / s, a.z / s}; }
TALUS_HD inline Real dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
TALUS_HD inline Vec3 cross(const Vec3& a, const Vec3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
TALUS_HD inline Real norm2(const Vec3& a) { return dot(a, a); }
TALUS_HD inline Real norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
TALUS_HD inline Vec3 normalized(const Vec3& a) {
    const Real n = norm(a);
    return n > 0 ? a / n : Vec3{};
}

}  // namespace talus
