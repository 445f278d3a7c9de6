#include "tools/sim/ap_clock.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <unsupported/Eigen/FFT>

#include "tools/sim/core_random.hpp"

namespace seampos::sim {

namespace {

constexpr double kPi = std::numbers::pi;

// Kasdin's impulse response of the 1/f^alpha filter: h0 = 1, hk = hk-1 (alpha/2 + k - 1) / k.
std::vector<double> kasdin_filter(double alpha, std::size_t n) {
    std::vector<double> f;
    f.reserve(n);
    double c = 1.0;
    for (std::size_t k = 0; k < n; ++k) {
        if (k > 0) c *= (alpha / 2.0 + static_cast<double>(k) - 1.0) / static_cast<double>(k);
        f.push_back(c);
    }
    return f;
}

// Linear convolution of w with f, first n terms, by zero-padded FFT (the flicker
// filter is as long as the series, so direct convolution would be O(n^2)).
std::vector<double> convolve_head(const std::vector<double>& w, const std::vector<double>& f) {
    const std::size_t n = w.size();
    std::size_t size = 1;
    while (size < 2 * n) size <<= 1;
    std::vector<double> a(size, 0.0);
    std::vector<double> b(size, 0.0);
    std::copy(w.begin(), w.end(), a.begin());
    std::copy(f.begin(), f.end(), b.begin());
    Eigen::FFT<double> fft;
    std::vector<std::complex<double>> fa;
    std::vector<std::complex<double>> fb;
    fft.fwd(fa, a);
    fft.fwd(fb, b);
    for (std::size_t i = 0; i < fa.size(); ++i) fa[i] *= fb[i];
    std::vector<double> out;
    fft.inv(out, fa);
    out.resize(n);
    return out;
}

// 1/f^alpha noise with one-sided PSD h f^-alpha at low frequency (alpha = 0, 1, 2):
// white input variance Q = h (2 pi)^alpha tau0^(alpha - 1) / 2 (Kasdin eq. 118).
std::vector<double> colored(double alpha, double h, double tau0_s, std::size_t n, Rng& rng) {
    const double q = h * std::pow(2.0 * kPi, alpha) * std::pow(tau0_s, alpha - 1.0) / 2.0;
    const double sigma = std::sqrt(q);
    std::vector<double> w(n);
    for (double& v : w) v = sigma * standard_normal(rng);
    if (alpha == 0.0) return w;
    if (alpha == 2.0) {  // the filter is all ones: a running sum
        for (std::size_t k = 1; k < n; ++k) w[k] += w[k - 1];
        return w;
    }
    return convolve_head(w, kasdin_filter(alpha, n));
}

// Phase from fractional frequency: x[k] = tau0 * sum_{j<k} y[j].
std::vector<double> integrate(const std::vector<double>& y, double tau0_s) {
    std::vector<double> x(y.size(), 0.0);
    for (std::size_t k = 1; k < y.size(); ++k) x[k] = x[k - 1] + y[k - 1] * tau0_s;
    return x;
}

}  // namespace

std::vector<double> power_law_phase(ClockNoiseType type, double h, double tau0_s, std::size_t n, Rng& rng) {
    // Phase types are generated as x with S_x = S_y / (2 pi f)^2 = h / (4 pi^2) f^(alpha-2).
    const double to_phase = 1.0 / (4.0 * kPi * kPi);
    switch (type) {
    case ClockNoiseType::WhitePhase: return colored(0.0, h * to_phase, tau0_s, n, rng);
    case ClockNoiseType::FlickerPhase: return colored(1.0, h * to_phase, tau0_s, n, rng);
    case ClockNoiseType::WhiteFrequency: return integrate(colored(0.0, h, tau0_s, n, rng), tau0_s);
    case ClockNoiseType::FlickerFrequency: return integrate(colored(1.0, h, tau0_s, n, rng), tau0_s);
    case ClockNoiseType::RandomWalkFrequency: return integrate(colored(2.0, h, tau0_s, n, rng), tau0_s);
    }
    throw std::logic_error("power_law_phase: unknown noise type");
}

std::vector<double> power_law_phase(const ClockNoiseH& h, double tau0_s, std::size_t n, Rng& rng) {
    const std::pair<ClockNoiseType, double> parts[] = {
        {ClockNoiseType::WhitePhase, h.h2},        {ClockNoiseType::FlickerPhase, h.h1},
        {ClockNoiseType::WhiteFrequency, h.h0},    {ClockNoiseType::FlickerFrequency, h.hm1},
        {ClockNoiseType::RandomWalkFrequency, h.hm2}};
    std::vector<double> x(n, 0.0);
    for (const auto& [type, level] : parts) {
        // Always draw, even for h = 0, so one h-value never shifts another type's numbers.
        const std::vector<double> part = power_law_phase(type, level * h.scale, tau0_s, n, rng);
        for (std::size_t k = 0; k < n; ++k) x[k] += part[k];
    }
    return x;
}

double overlapping_adev(const std::vector<double>& x_s, double tau0_s, std::size_t m) {
    if (m == 0 || x_s.size() < 2 * m + 1) return std::nan("");
    const std::size_t terms = x_s.size() - 2 * m;
    double sum = 0.0;
    for (std::size_t i = 0; i < terms; ++i) {
        const double d = x_s[i + 2 * m] - 2.0 * x_s[i + m] + x_s[i];
        sum += d * d;
    }
    const double tau = static_cast<double>(m) * tau0_s;
    return std::sqrt(sum / (2.0 * tau * tau * static_cast<double>(terms)));
}

double expected_avar(ClockNoiseType type, double h, double tau_s, double fh_hz) {
    const double four_pi2_tau2 = 4.0 * kPi * kPi * tau_s * tau_s;
    switch (type) {
    case ClockNoiseType::WhitePhase: return 3.0 * h * fh_hz / four_pi2_tau2;
    case ClockNoiseType::FlickerPhase:
        return h * (1.038 + 3.0 * std::log(2.0 * kPi * fh_hz * tau_s)) / four_pi2_tau2;
    case ClockNoiseType::WhiteFrequency: return h / (2.0 * tau_s);
    case ClockNoiseType::FlickerFrequency: return 2.0 * h * std::numbers::ln2;
    case ClockNoiseType::RandomWalkFrequency: return h * 2.0 * kPi * kPi * tau_s / 3.0;
    }
    throw std::logic_error("expected_avar: unknown noise type");
}

double expected_avar(const ClockNoiseH& h, double tau_s, double fh_hz) {
    return h.scale * (expected_avar(ClockNoiseType::WhitePhase, h.h2, tau_s, fh_hz) +
                      expected_avar(ClockNoiseType::FlickerPhase, h.h1, tau_s, fh_hz) +
                      expected_avar(ClockNoiseType::WhiteFrequency, h.h0, tau_s, fh_hz) +
                      expected_avar(ClockNoiseType::FlickerFrequency, h.hm1, tau_s, fh_hz) +
                      expected_avar(ClockNoiseType::RandomWalkFrequency, h.hm2, tau_s, fh_hz));
}

ApClock::ApClock(double offset_ppm, std::int64_t start_ns, const ClockNoiseH& h, double step_s,
                 std::int64_t duration_ns, Rng& rng)
    : offset_ppm_(offset_ppm), start_ns_(start_ns), step_ns_(step_s * 1e9) {
    const auto n = static_cast<std::size_t>(std::ceil(static_cast<double>(duration_ns) / step_ns_)) + 2;
    drift_ns_ = power_law_phase(h, step_s, n, rng);
    // Count the drift from zero at the start so start_ns is the clock's reading at t = 0
    // up to the white/flicker phase of that instant.
    const double x0 = drift_ns_.empty() ? 0.0 : drift_ns_[0];
    for (double& v : drift_ns_) v = (v - x0) * 1e9;
}

ApClock ApClock::synced(std::int64_t utc_start_ns, double resync_s, double sync_sigma_ns, const ClockNoiseH& h,
                        double step_s, std::int64_t duration_ns, Rng& rng, const ReferenceClock* reference) {
    ApClock clock(0.0, utc_start_ns, h, step_s, duration_ns, rng);
    std::vector<double>& d = clock.drift_ns_;
    const std::int64_t steps = steps_per_setting(resync_s, step_s);
    const std::size_t per = steps > 0 ? static_cast<std::size_t>(steps) : d.size();
    for (std::size_t k0 = 0; k0 < d.size(); k0 += per) {
        const double setting_error_ns =
            reference != nullptr ? reference->error_ns(std::llround(static_cast<double>(k0) * clock.step_ns_))
                                 : sync_sigma_ns * standard_normal(rng);
        const double at_setting = d[k0];
        for (std::size_t k = k0; k < std::min(d.size(), k0 + per); ++k) d[k] = d[k] - at_setting + setting_error_ns;
    }
    return clock;
}

ReferenceClock::ReferenceClock(double offset_sigma_ns, const ClockNoiseH& h, double step_s, std::int64_t duration_ns,
                               Rng& rng)
    : offset_ns_(offset_sigma_ns * standard_normal(rng)), drift_(0.0, 0, h, step_s, duration_ns, rng) {}

// Grid points per setting (at least one, so each setting holds for a step).
std::int64_t ApClock::steps_per_setting(double resync_s, double step_s) {
    return resync_s > 0.0 ? std::max<std::int64_t>(1, std::llround(resync_s / step_s)) : 0;
}

std::int64_t ApClock::setting_period_ns(double resync_s, double step_s) {
    return std::llround(static_cast<double>(steps_per_setting(resync_s, step_s)) * step_s * 1e9);
}

double ApClock::drift_ns(std::int64_t t_ns) const {
    const double pos = static_cast<double>(t_ns) / step_ns_;
    if (pos <= 0.0) return drift_ns_.front();
    const auto k = static_cast<std::size_t>(pos);
    if (k + 1 >= drift_ns_.size()) return drift_ns_.back();
    const double frac = pos - static_cast<double>(k);
    return drift_ns_[k] + frac * (drift_ns_[k + 1] - drift_ns_[k]);
}

std::int64_t ApClock::read_ns(std::int64_t t_ns) const {
    const double rate_part = static_cast<double>(t_ns) * offset_ppm_ * 1e-6;
    return start_ns_ + t_ns + std::llround(rate_part + drift_ns(t_ns));
}

std::int64_t ApClock::true_from_clock_ns(std::int64_t clock_ns) const {
    // Fixed-point iteration: the drift's slope is tiny (|dC_drift/dt| << 1), so
    // a few steps of t <- t - (read(t) - clock) / (1 + offset) converge to 1 ns.
    const double rate = 1.0 + offset_ppm_ * 1e-6;
    auto t = static_cast<std::int64_t>(std::llround(static_cast<double>(clock_ns - start_ns_) / rate));
    for (int i = 0; i < 8; ++i) {
        const std::int64_t err = read_ns(t) - clock_ns;
        if (err == 0) break;
        t -= std::llround(static_cast<double>(err) / rate);
    }
    return t;
}

}  // namespace seampos::sim
