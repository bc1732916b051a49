#include "talus/analysis/inversion.hpp"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <stdexcept>

#include "talus/core/error.hpp"
#include "talus/io/table.hpp"

namespace talus::analysis {

namespace {

constexpr std::size_t max_unknowns = 6000;  // 3 x samples: a dense 6000 x 6000 solve is minutes and 300 MB

/// The constant step of a table's times; InputError at the first uneven one.
double step_of(const io::NumericTable& t) {
    const auto& time = t.column("time");
    if (time.size() < 2) throw InputError(Diagnostic{t.file.string(), 0, 0, "", "has fewer than 2 rows; expected a series"});
    const double dt = (time.back() - time.front()) / static_cast<double>(time.size() - 1);
    for (std::size_t k = 1; k < time.size(); ++k)
        if (!(std::fabs(time[k] - time[k - 1] - dt) <= 1e-6 * dt))
            throw InputError(Diagnostic{t.file.string(), t.lines[k], 1, "",
                                        fmt::format("time {} is not one step ({} s) after {}; expected evenly spaced times", time[k], dt, time[k - 1])});
    return dt;
}

/// The convolution matrix: row (station, component k, sample n), column (force component j,
/// sample m) holds dt g_kj(t_{n-m}) (zero for m > n, and past the Green's function's end).
Eigen::MatrixXd convolution_matrix(const std::vector<Station>& stations, std::size_t n) {
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(3 * n * stations.size()), static_cast<Eigen::Index>(3 * n));
    for (std::size_t s = 0; s < stations.size(); ++s)
        for (std::size_t k = 0; k < 3; ++k)
            for (std::size_t j = 0; j < 3; ++j) {
                const auto& gkj = stations[s].green[k][j];
                for (std::size_t row = 0; row < n; ++row)
                    for (std::size_t lag = 0; lag <= row && lag < gkj.size(); ++lag)
                        g(static_cast<Eigen::Index>((s * 3 + k) * n + row), static_cast<Eigen::Index>(j * n + row - lag)) = stations[s].dt * gkj[lag];
            }
    return g;
}

}  // namespace

Station read_station(const std::filesystem::path& record, const std::filesystem::path& green) {
    const auto d = io::read_numeric_table(record, {"time", "e", "n", "z"});
    const auto g = io::read_numeric_table(green, {"time", "g_ex", "g_ey", "g_ez", "g_nx", "g_ny", "g_nz", "g_zx", "g_zy", "g_zz"});
    Station s;
    s.name = record.string();
    s.dt = step_of(d);
    s.t0 = d.column("time").front();
    const double gdt = step_of(g);
    if (std::fabs(gdt - s.dt) > 1e-6 * s.dt)
        throw InputError(Diagnostic{green.string(), 0, 0, "",
                                    fmt::format("has a time step of {} s and the record {} has {} s; expected the same step", gdt, record.string(), s.dt)});
    if (std::fabs(g.column("time").front()) > 1e-6 * s.dt)
        throw InputError(Diagnostic{green.string(), g.lines.front(), 1, "",
                                    fmt::format("starts at t = {} s; expected Green's functions from the force's onset, t = 0", g.column("time").front())});
    s.record = {d.column("e"), d.column("n"), d.column("z")};
    const char* names[3] = {"e", "n", "z"};
    const char* force[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j) s.green[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] = g.column(fmt::format("g_{}{}", names[k], force[j]));
    return s;
}

std::array<std::vector<double>, 3> forward_records(const Station& green, const std::array<std::vector<double>, 3>& force) {
    const std::size_t n = force[0].size();
    std::array<std::vector<double>, 3> d;
    for (std::size_t k = 0; k < 3; ++k) {
        d[k].assign(n, 0);
        for (std::size_t j = 0; j < 3; ++j)
            for (std::size_t t = 0; t < n; ++t)
                for (std::size_t lag = 0; lag <= t && lag < green.green[k][j].size(); ++lag) d[k][t] += green.dt * green.green[k][j][lag] * force[j][t - lag];
    }
    return d;
}

Inversion invert_force(const std::vector<Station>& stations, std::optional<double> alpha) {
    if (stations.empty()) throw std::invalid_argument("no station: expected at least one --record with its --green");
    const Station& first = stations.front();
    const std::size_t n = first.record[0].size();
    for (const Station& s : stations) {
        if (std::fabs(s.dt - first.dt) > 1e-6 * first.dt || std::fabs(s.t0 - first.t0) > 1e-6 * first.dt || s.record[0].size() != n)
            throw std::invalid_argument(fmt::format("{} has {} samples from t = {} s every {} s, {} has {} from {} s every {} s; expected the same "
                                                    "times at every station",
                                                    s.name, s.record[0].size(), s.t0, s.dt, first.name, n, first.t0, first.dt));
    }
    if (3 * n > max_unknowns)
        throw std::invalid_argument(fmt::format("{} samples make {} unknowns, more than a dense solve takes ({}); expected shorter records or a "
                                                "coarser time step (decimate after low-pass filtering)",
                                                n, 3 * n, max_unknowns));
    const Eigen::MatrixXd g = convolution_matrix(stations, n);
    Eigen::VectorXd d(g.rows());
    for (std::size_t s = 0; s < stations.size(); ++s)
        for (std::size_t k = 0; k < 3; ++k)
            for (std::size_t t = 0; t < n; ++t) d(static_cast<Eigen::Index>((s * 3 + k) * n + t)) = stations[s].record[k][t];
    Inversion out;
    out.t0 = first.t0;
    out.dt = first.dt;
    Eigen::VectorXd f;
    if (alpha) {
        if (!(*alpha > 0)) throw std::invalid_argument(fmt::format("alpha = {}; expected a damping > 0 (or auto)", *alpha));
        out.alpha = *alpha;
        // Least squares of [G*; alpha I] F = [d; 0] by QR: the normal equations would square G*'s
        // condition, and a real G* is singular where the records cannot see the force.
        Eigen::MatrixXd stacked(g.rows() + g.cols(), g.cols());
        stacked << g, *alpha * Eigen::MatrixXd::Identity(g.cols(), g.cols());
        Eigen::VectorXd rhs = Eigen::VectorXd::Zero(stacked.rows());
        rhs.head(d.size()) = d;
        f = stacked.householderQr().solve(rhs);
    } else {
        // One SVD gives the damped solution for every alpha: F = sum s_i / (s_i^2 + alpha^2) (u_i . d) v_i.
        const Eigen::BDCSVD<Eigen::MatrixXd> svd(g, Eigen::ComputeThinU | Eigen::ComputeThinV);
        const Eigen::VectorXd sv = svd.singularValues(), beta = svd.matrixU().transpose() * d;
        const double outside = std::max(0.0, d.squaredNorm() - beta.squaredNorm());  // the part of d no force can make
        const int trials = 60;
        std::vector<double> alphas(trials), kappa(trials, -1e300), speeds(trials, 0);
        for (int q = 0; q < trials; ++q) {
            const double a = sv(0) * std::pow(10.0, -8.0 + 9.0 * q / (trials - 1));
            // eta = ||F||, rho = ||G* F - d|| and their derivatives in alpha, from the singular
            // values (Hansen, Regularization Tools, lcfun): no differences of nearly equal numbers.
            double eta2 = 0, rho2 = outside, phi = 0, psi = 0, dphi = 0, dpsi = 0;
            for (Eigen::Index i = 0; i < sv.size(); ++i) {
                const double s = sv(i), fi = s * s / (s * s + a * a), cf = 1 - fi;
                const double f1 = -2 * fi * cf / a, f2 = -f1 * (3 - 4 * fi) / a;
                const double b2 = beta(i) * beta(i), xi2 = s > 0 ? b2 / (s * s) : 0;
                eta2 += fi * fi * xi2;
                rho2 += cf * cf * b2;
                phi += fi * f1 * xi2;
                psi += cf * f1 * b2;
                dphi += (f1 * f1 + fi * f2) * xi2;
                dpsi += (-f1 * f1 + cf * f2) * b2;
            }
            const double eta = std::sqrt(eta2), rho = std::sqrt(rho2);
            alphas[static_cast<std::size_t>(q)] = a;
            out.l_curve.push_back({a, rho, eta});
            if (!(eta > 0 && rho > 0)) continue;
            const double deta = phi / eta, drho = -psi / rho;
            const double ddeta = dphi / eta - deta * deta / eta, ddrho = -dpsi / rho - drho * drho / rho;
            const double dlog_eta = deta / eta, dlog_rho = drho / rho;
            const double ddlog_eta = ddeta / eta - dlog_eta * dlog_eta, ddlog_rho = ddrho / rho - dlog_rho * dlog_rho;
            const double speed = dlog_rho * dlog_rho + dlog_eta * dlog_eta;
            speeds[static_cast<std::size_t>(q)] = a * std::sqrt(speed);  // per unit of log alpha
            if (speed > 0) kappa[static_cast<std::size_t>(q)] = (dlog_rho * ddlog_eta - ddlog_rho * dlog_eta) / std::pow(speed, 1.5);
        }
        // Where the curve barely moves (alpha far below the singular values that matter: the same
        // solution whatever alpha), round-off has any curvature: only where it moves counts.
        const double fastest = *std::max_element(speeds.begin(), speeds.end());
        for (int q = 0; q < trials; ++q)
            if (speeds[static_cast<std::size_t>(q)] < 1e-2 * fastest) kappa[static_cast<std::size_t>(q)] = -1e300;
        const auto best = static_cast<std::size_t>(std::max_element(kappa.begin(), kappa.end()) - kappa.begin());
        out.alpha = alphas[best];
        out.alpha_from_l_curve = true;
        Eigen::VectorXd w(sv.size());
        for (Eigen::Index i = 0; i < sv.size(); ++i) w(i) = sv(i) > 0 ? sv(i) / (sv(i) * sv(i) + out.alpha * out.alpha) * beta(i) : 0;
        f = svd.matrixV() * w;
    }
    out.residual_norm = (g * f - d).norm();
    out.force_norm = f.norm();
    for (std::size_t j = 0; j < 3; ++j) {
        out.force[j].resize(n);
        for (std::size_t t = 0; t < n; ++t) out.force[j][t] = f(static_cast<Eigen::Index>(j * n + t));
    }
    return out;
}

}  // namespace talus::analysis
