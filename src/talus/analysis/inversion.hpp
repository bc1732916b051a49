#pragma once
// The force history of a landslide from seismic records (seed 004 Eq. 1; Allstadt 2013): a
// single-force source F(t) seen at stations whose displacement is the force convolved with
// Green's functions, inverted with Tikhonov damping,
//   F = (G*^T G* + alpha^2 I)^-1 G*^T d,
// G* the convolution matrix of every station's records. docs/analysis.md, "Force inversion".
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace talus::analysis {

/// One station: its displacement record (e, n, z [m], at times t0 + n dt) and its Green's
/// functions, g[k][j] the displacement of component k (e, n, z) for a unit impulse of force
/// component j (x east, y north, z up), sampled at 0, dt, 2 dt, ... [m / (N s)].
struct Station {
    std::string name;  // for messages: the record's file
    double t0 = 0, dt = 0;
    std::array<std::vector<double>, 3> record;
    std::array<std::array<std::vector<double>, 3>, 3> green;
};

/// Reads `time,e,n,z` and `time,g_ex,g_ey,g_ez,g_nx,g_ny,g_nz,g_zx,g_zy,g_zz`. Throws
/// InputError naming the file for uneven times, a Green's function that does not start at
/// t = 0, or steps that differ between the two files.
Station read_station(const std::filesystem::path& record, const std::filesystem::path& green);

struct Inversion {
    double t0 = 0, dt = 0;
    std::array<std::vector<double>, 3> force;  // fx, fy, fz [N] on the records' times
    double alpha = 0;                          // the damping used
    double residual_norm = 0, force_norm = 0;  // ||G* F - d||, ||F||
    bool alpha_from_l_curve = false;
    // The L-curve, where alpha was chosen on it: alpha, ||G* F - d||, ||F|| per trial.
    std::vector<std::array<double, 3>> l_curve;
};

/// The force on the records' times, the causal convolution including the time step:
///   d_k(t_n) = dt sum_m sum_j g_kj(t_m) F_j(t_{n-m}).
/// alpha > 0 is used as given; without one it is the corner of the L-curve: the largest
/// curvature of log ||F|| against log ||G* F - d|| (its derivatives from the singular values,
/// as Hansen's Regularization Tools) over 60 alphas spaced
/// logarithmically from 1e-8 to 10 times the largest singular value, among those where the
/// curve moves (its speed in log alpha at least 1 % of its fastest). Throws std::invalid_argument for stations whose times or
/// lengths differ, no stations, or a problem too large for a dense solve.
Inversion invert_force(const std::vector<Station>& stations, std::optional<double> alpha = std::nullopt);

/// Synthetic records of a known force (for tests and for checking a set-up): d = G* F.
std::array<std::vector<double>, 3> forward_records(const Station& green, const std::array<std::vector<double>, 3>& force);

}  // namespace talus::analysis
