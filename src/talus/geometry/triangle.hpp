#pragma once
// Closest point on a triangle, with the feature it lies on (face, edge or vertex).
#include "talus/core/vec3.hpp"

namespace talus::geometry {

enum class Feature : int { face = 0, edge = 1, vertex = 2 };

struct ClosestPoint {
    Vec3 point;
    Feature feature;
    int local;  // edge 0 = (a,b), 1 = (b,c), 2 = (c,a); vertex 0 = a, 1 = b, 2 = c
};

/// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5),
/// classified by Voronoi region so that mesh contacts can be de-duplicated per feature.
TALUS_HD inline ClosestPoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const Real d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return {a, Feature::vertex, 0};
    const Vec3 bp = p - b;
    const Real d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return {b, Feature::vertex, 1};
    const Real vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return {a + (d1 / (d1 - d3)) * ab, Feature::edge, 0};
    const Vec3 cp = p - c;
    const Real d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return {c, Feature::vertex, 2};
    const Real vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return {a + (d2 / (d2 - d6)) * ac, Feature::edge, 2};
    const Real va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) { return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), Feature::edge, 1}; }
    const Real denom = 1 / (va + vb + vc);
    return {a + (vb * denom) * ab + (vc * denom) * ac, Feature::face, 0};
}

}  // namespace talus::geometry
