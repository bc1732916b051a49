#pragma once
// Filtering of uniformly sampled series: a digital Butterworth band-pass in second-order
// sections and its zero-phase (forward-backward) application, as seismologists band-limit
// inverted force histories before comparing them (seed 004: 30-140 s). The design and the
// padding follow scipy.signal's butter(..., output="sos") and sosfiltfilt, so that a result can
// be checked against scipy to round-off (tests/scripts/check_bandpass.py).
#include <array>
#include <vector>

namespace talus::analysis {

/// One second-order section, b0 + b1 z^-1 + b2 z^-2 over 1 + a1 z^-1 + a2 z^-2.
struct Section {
    double b0, b1, b2, a1, a2;
};

/// A Butterworth band-pass of `order` (the low-pass prototype's: 2 x order poles, as scipy's
/// butter(order, [f_low, f_high], btype="band")) for a series sampled every `dt` seconds,
/// passing periods between period_min and period_max [s]: the analog prototype's corners are
/// prewarped, mapped low-pass -> band-pass, then bilinear; the gain is 1 at the centre.
/// Throws std::invalid_argument for periods that are not 0 < 2 dt < period_min < period_max.
std::vector<Section> butterworth_bandpass(int order, double period_min, double period_max, double dt);

/// |H(f)| of the sections at frequency f [Hz] for a sampling step dt (the design's check).
double gain(const std::vector<Section>& sections, double frequency, double dt);

/// The sections applied forward then backward (zero phase, squared magnitude), with the series
/// extended at both ends by odd reflection over 3 (2 sections + 1) samples and each pass
/// started from the filter's steady state for its first sample (scipy's sosfiltfilt).
/// Throws std::invalid_argument when the series is not longer than that extension.
std::vector<double> filtfilt(const std::vector<Section>& sections, const std::vector<double>& x);

}  // namespace talus::analysis
