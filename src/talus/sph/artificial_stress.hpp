#pragma once
// The artificial stress against the tensile instability (Gray, Monaghan and Swift 2001; as Bui
// et al. 2008 use it for soil): in the principal axes of a particle's stress, each tensile
// principal stress s_a > 0 gets R_a = -epsilon s_a, compressive ones none; R is rotated back.
// The momentum equation then adds sum_j m_j (R_i / rho_i^2 + R_j / rho_j^2) f_ij^n grad W_ij
// with f_ij = W(r_ij) / W(dx), which pushes apart pairs that tension would clump.
#include <cmath>

#include "talus/core/hd.hpp"
#include "talus/sph/rheology.hpp"

namespace talus::sph {

/// R for the stress s (positive in tension). Plane strain (planar): the x-z block has its own
/// principal axes and yy is principal. 3D: cyclic Jacobi rotations, to round-off.
TALUS_HD inline Sym3 artificial_stress(const Sym3& s, Real epsilon, bool planar) {
    auto tension = [epsilon](Real v) { return v > 0 ? -epsilon * v : Real(0); };
    if (planar) {
        // Principal values of [[xx, xz], [xz, zz]] and the angle theta of the first axis.
        const Real mean = Real(0.5) * (s.xx + s.zz), half = Real(0.5) * (s.xx - s.zz);
        const Real radius = std::sqrt(half * half + s.xz * s.xz);
        const Real r1 = tension(mean + radius), r2 = tension(mean - radius);
        Sym3 r;
        r.yy = tension(s.yy);
        if (r1 == 0 && r2 == 0) return r;
        const Real theta = Real(0.5) * std::atan2(s.xz, half), c = std::cos(theta), sn = std::sin(theta);
        r.xx = c * c * r1 + sn * sn * r2;
        r.zz = sn * sn * r1 + c * c * r2;
        r.xz = c * sn * (r1 - r2);
        return r;
    }
    // a = V diag V^T by Jacobi rotations on the symmetric matrix a (row-major, 3 x 3).
    Real a[3][3] = {{s.xx, s.xy, s.xz}, {s.xy, s.yy, s.yz}, {s.xz, s.yz, s.zz}};
    Real v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int sweep = 0; sweep < 12; ++sweep) {
        const Real off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        const Real scale = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (off <= Real(1e-30) * scale || off == 0) break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                if (a[p][q] == 0) continue;
                const Real theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
                const Real t = (theta >= 0 ? 1 : -1) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
                const Real c = 1 / std::sqrt(t * t + 1), sn = t * c;
                for (int k = 0; k < 3; ++k) {  // a <- a J
                    const Real akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - sn * akq;
                    a[k][q] = sn * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {  // a <- J^T a
                    const Real apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - sn * aqk;
                    a[q][k] = sn * apk + c * aqk;
                }
                for (int k = 0; k < 3; ++k) {  // v <- v J
                    const Real vkp = v[k][p], vkq = v[k][q];
                    v[k][p] = c * vkp - sn * vkq;
                    v[k][q] = sn * vkp + c * vkq;
                }
            }
    }
    const Real r[3] = {tension(a[0][0]), tension(a[1][1]), tension(a[2][2])};
    Sym3 out;
    if (r[0] == 0 && r[1] == 0 && r[2] == 0) return out;
    auto entry = [&](int i, int j) { return v[i][0] * r[0] * v[j][0] + v[i][1] * r[1] * v[j][1] + v[i][2] * r[2] * v[j][2]; };
    out.xx = entry(0, 0);
    out.yy = entry(1, 1);
    out.zz = entry(2, 2);
    out.xy = entry(0, 1);
    out.xz = entry(0, 2);
    out.yz = entry(1, 2);
    return out;
}

}  // namespace talus::sph
