#include "talus/analysis/signal.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

namespace talus::analysis {

namespace {

using Complex = std::complex<double>;

/// Direct form II transposed, section by section, from the states z (two a section), which it
/// updates.
void run_sections(const std::vector<Section>& sections, std::vector<double>& x, std::vector<std::array<double, 2>>& z) {
    for (double& v : x) {
        double in = v;
        for (std::size_t s = 0; s < sections.size(); ++s) {
            const Section& c = sections[s];
            const double y = c.b0 * in + z[s][0];
            z[s][0] = c.b1 * in - c.a1 * y + z[s][1];
            z[s][1] = c.b2 * in - c.a2 * y;
            in = y;
        }
        v = in;
    }
}

/// The states of a cascade in steady state for a constant input 1 (scipy's sosfilt_zi): each
/// section's lfilter_zi, scaled by the DC gain of the sections before it.
std::vector<std::array<double, 2>> steady_states(const std::vector<Section>& sections) {
    std::vector<std::array<double, 2>> zi(sections.size());
    double scale = 1;
    for (std::size_t s = 0; s < sections.size(); ++s) {
        const Section& c = sections[s];
        // (I - A^T) zi = b[1:] - a[1:] b0, with A the companion matrix of a.
        const double m00 = 1 + c.a1, m01 = -1, m10 = c.a2, m11 = 1;
        const double r0 = c.b1 - c.a1 * c.b0, r1 = c.b2 - c.a2 * c.b0;
        const double det = m00 * m11 - m01 * m10;
        zi[s] = {scale * (r0 * m11 - m01 * r1) / det, scale * (m00 * r1 - m10 * r0) / det};
        scale *= (c.b0 + c.b1 + c.b2) / (1 + c.a1 + c.a2);
    }
    return zi;
}

}  // namespace

std::vector<Section> butterworth_bandpass(int order, double period_min, double period_max, double dt) {
    if (!(order >= 1 && dt > 0 && period_min > 2 * dt && period_max > period_min))
        throw std::invalid_argument(fmt::format("a band of periods {} to {} s cannot be passed at a time step of {} s; expected 2 dt < "
                                                "period_min < period_max (the shortest period at least two steps)",
                                                period_min, period_max, dt));
    const double fs = 1 / dt;
    // Prewarped analog corners [rad/s], so that the digital filter's corners fall where asked.
    const double w1 = 2 * fs * std::tan(std::numbers::pi / (period_max * fs));
    const double w2 = 2 * fs * std::tan(std::numbers::pi / (period_min * fs));
    const double bw = w2 - w1, w0 = std::sqrt(w1 * w2);
    std::vector<Complex> poles;
    for (int k = 1; k <= order; ++k) {
        // The prototype's left-half-plane poles, then each mapped by s -> (s^2 + w0^2) / (s bw).
        const Complex p = std::polar(1.0, std::numbers::pi * (2.0 * k + order - 1) / (2.0 * order));
        const Complex root = std::sqrt(p * p * bw * bw - 4 * w0 * w0);
        for (const Complex& s : {(p * bw + root) / 2.0, (p * bw - root) / 2.0}) poles.push_back((2 * fs + s) / (2 * fs - s));  // bilinear
    }
    // Conjugate pairs: the poles in the upper half plane, each with its conjugate. Every section
    // gets one of the band-pass's zeros at z = 1 and one at z = -1: b = 1 - z^-2.
    std::vector<Section> sections;
    for (const Complex& z : poles)
        if (z.imag() > 0) sections.push_back({1, 0, -1, -2 * z.real(), std::norm(z)});
    if (static_cast<int>(sections.size()) != order) throw std::logic_error("butterworth_bandpass: poles are not in conjugate pairs");
    // Unit gain at the centre frequency (where the analog band-pass has |H| = 1 exactly).
    const double centre = 2 * fs * std::atan(w0 / (2 * fs)) / (2 * std::numbers::pi);
    const double g = gain(sections, centre, dt);
    sections[0].b0 /= g;
    sections[0].b1 /= g;
    sections[0].b2 /= g;
    return sections;
}

double gain(const std::vector<Section>& sections, double frequency, double dt) {
    const Complex z1 = std::polar(1.0, -2 * std::numbers::pi * frequency * dt), z2 = z1 * z1;  // z^-1, z^-2
    Complex h = 1;
    for (const Section& c : sections) h *= (c.b0 + c.b1 * z1 + c.b2 * z2) / (1.0 + c.a1 * z1 + c.a2 * z2);
    return std::abs(h);
}

std::vector<double> filtfilt(const std::vector<Section>& sections, const std::vector<double>& x) {
    const std::size_t pad = 3 * (2 * sections.size() + 1), n = x.size();
    if (n <= pad)
        throw std::invalid_argument(fmt::format("a series of {} samples is too short to band-pass; expected more than {}", n, pad));
    // Odd extension: 2 x[0] - x[pad..1], x, 2 x[n-1] - x[n-2..n-1-pad].
    std::vector<double> ext;
    ext.reserve(n + 2 * pad);
    for (std::size_t k = pad; k >= 1; --k) ext.push_back(2 * x[0] - x[k]);
    ext.insert(ext.end(), x.begin(), x.end());
    for (std::size_t k = 1; k <= pad; ++k) ext.push_back(2 * x[n - 1] - x[n - 1 - k]);
    const auto zi = steady_states(sections);
    auto pass = [&](std::vector<double>& v) {
        auto z = zi;
        for (auto& s : z) s = {s[0] * v.front(), s[1] * v.front()};
        run_sections(sections, v, z);
    };
    pass(ext);
    std::reverse(ext.begin(), ext.end());
    pass(ext);
    std::reverse(ext.begin(), ext.end());
    return {ext.begin() + static_cast<std::ptrdiff_t>(pad), ext.begin() + static_cast<std::ptrdiff_t>(pad + n)};
}

}  // namespace talus::analysis
