// Seeded synthetic PPS + NMEA for one device clock, with the truth to score
// a ClockMapper against. The device oscillator follows the same power-law
// model (white FM + random-walk FM) the filter assumes, on top of a constant
// frequency offset.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "engine/time/clock_mapper.hpp"
#include "hal/time.hpp"

namespace seampos::test {

// The mapper's defaults with the PPS jitter the scenario simulates.
inline engine::ClockMapperConfig config_for(double pps_jitter_ns) {
    engine::ClockMapperConfig c;
    c.pps_sigma_ns = pps_jitter_ns;
    return c;
}

// POSIX seconds of a civil UTC time; second 60 normalises to the next day's
// 00:00:00, exactly as the NMEA decoder adds the time of day to the date.
inline std::int64_t posix_s(int y, unsigned m, unsigned d, int hh, int mm, int ss) {
    using namespace std::chrono;
    const sys_days day{year{y} / month{m} / d};
    return duration_cast<seconds>(day.time_since_epoch()).count() + hh * 3600 + mm * 60 + ss;
}

struct SimConfig {
    std::uint64_t seed = 1;
    int seconds = 600;
    double rate_ppm = 50.0;  // UTC gains this much on the device's monotonic clock
    engine::ClockNoise noise;
    double pps_jitter_ns = 20.0;
    int pps_from_s = 0;      // first second with an edge
    int pps_until_s = -1;    // first second without edges again (-1: never)
    double latency_mean_ns = 150e6;
    double latency_jitter_ns = 20e6;
    bool nmea_before_edge = false;  // the sentence naming S is sent before the edge of S
    std::int64_t utc0_s = posix_s(2025, 6, 30, 23, 50, 0);
    std::int64_t mono0_ns = 12'345'678'901'234;
    std::map<int, int> label_adjust;  // second index → -1 (label repeats: leap) / +1 (skips)
    std::set<int> drop_edges;
    std::map<int, double> doubled_after_ns;  // extra edge this long after the real one
    std::map<int, double> outlier_ns;        // edge displaced by this much
};

struct SimEvent {
    std::int64_t t_mono_ns;
    bool is_pps;
    std::int64_t t_utc_ns;  // NMEA only
};

class ClockSim {
public:
    explicit ClockSim(const SimConfig& c) : cfg_(c) { generate(); }

    const std::vector<SimEvent>& events() const { return events_; }
    const std::vector<std::int64_t>& second_mono_ns() const { return mono_; }
    std::int64_t label_s(int k) const { return label_[static_cast<std::size_t>(k)]; }
    double final_rate_ppb() const { return final_rate_ppb_; }

    // True POSIX UTC at a monotonic time, interpolated within the second.
    std::optional<double> truth_utc_rel_ns(std::int64_t t_ns, std::int64_t base_utc_ns) const {
        auto it = std::upper_bound(mono_.begin(), mono_.end(), t_ns);
        if (it == mono_.begin() || it == mono_.end()) return std::nullopt;
        const auto k = static_cast<std::size_t>(it - mono_.begin() - 1);
        const double frac = static_cast<double>(t_ns - mono_[k]) /
                            static_cast<double>(mono_[k + 1] - mono_[k]);
        return static_cast<double>(label_[k] * hal::kNsPerSecond - base_utc_ns) + frac * 1e9;
    }

private:
    void generate() {
        std::mt19937_64 rng(cfg_.seed);
        std::normal_distribution<double> n01(0.0, 1.0);
        const double q1 = cfg_.noise.h0 / 2.0;
        const double q2 = 2.0 * std::numbers::pi * std::numbers::pi * cfg_.noise.h_m2;
        double y = cfg_.rate_ppm * 1e-6;
        double mono_rel_ns = 0.0;
        std::int64_t label = cfg_.utc0_s;
        for (int k = 0; k <= cfg_.seconds; ++k) {
            if (k > 0) {
                const auto it = cfg_.label_adjust.find(k);
                label += 1 + (it == cfg_.label_adjust.end() ? 0 : it->second);
            }
            mono_.push_back(cfg_.mono0_ns + std::llround(mono_rel_ns));
            label_.push_back(label);
            mono_rel_ns += 1e9 / (1.0 + y) - std::sqrt(q1) * 1e9 * n01(rng);
            y += std::sqrt(q2) * n01(rng);
        }
        final_rate_ppb_ = y * 1e9;
        for (int k = 0; k < cfg_.seconds; ++k) add_second(k, rng, n01);
        std::stable_sort(events_.begin(), events_.end(), [](const SimEvent& a, const SimEvent& b) {
            return a.t_mono_ns < b.t_mono_ns;
        });
    }

    void add_second(int k, std::mt19937_64& rng, std::normal_distribution<double>& n01) {
        const std::int64_t m = mono_[static_cast<std::size_t>(k)];
        const bool pps = k >= cfg_.pps_from_s && (cfg_.pps_until_s < 0 || k < cfg_.pps_until_s);
        if (pps && !cfg_.drop_edges.contains(k)) {
            double t = static_cast<double>(m) + cfg_.pps_jitter_ns * n01(rng);
            if (auto o = cfg_.outlier_ns.find(k); o != cfg_.outlier_ns.end()) t += o->second;
            events_.push_back({static_cast<std::int64_t>(std::llround(t)), true, 0});
            if (auto d = cfg_.doubled_after_ns.find(k); d != cfg_.doubled_after_ns.end()) {
                events_.push_back({static_cast<std::int64_t>(std::llround(t + d->second)), true, 0});
            }
        }
        const double lat = std::max(1e6, cfg_.latency_mean_ns + cfg_.latency_jitter_ns * n01(rng));
        const std::int64_t named = label_[static_cast<std::size_t>(k + (cfg_.nmea_before_edge ? 1 : 0))];
        events_.push_back({m + std::llround(lat), false, named * hal::kNsPerSecond});
    }

    SimConfig cfg_;
    std::vector<std::int64_t> mono_;   // true monotonic time of each UTC second
    std::vector<std::int64_t> label_;  // its POSIX label
    std::vector<SimEvent> events_;
    double final_rate_ppb_ = 0.0;
};

struct Score {
    int n = 0;
    int within_3sigma = 0;
    double sum_err2_ns2 = 0.0;
    double sum_nees = 0.0;
    double max_abs_err_ns = 0.0;
    double sum_sigma_ns = 0.0;

    void add(double err_ns, double sigma_ns) {
        ++n;
        if (std::abs(err_ns) <= 3.0 * sigma_ns) ++within_3sigma;
        sum_err2_ns2 += err_ns * err_ns;
        sum_nees += (err_ns * err_ns) / (sigma_ns * sigma_ns);
        max_abs_err_ns = std::max(max_abs_err_ns, std::abs(err_ns));
        sum_sigma_ns += sigma_ns;
    }
    double rms_ns() const { return std::sqrt(sum_err2_ns2 / n); }
    double share_3sigma() const { return static_cast<double>(within_3sigma) / n; }
    double mean_nees() const { return sum_nees / n; }
    double mean_sigma_ns() const { return sum_sigma_ns / n; }
};

struct RunOptions {
    int converged_after_s = 30;  // seconds of the run not scored
    double lookahead_ns = 4e8;   // also score a query this far after each event ("now" + 0.4 s)
};

// Feeds the events in order and scores the mapping at each event time and a
// little after it, against the truth.
inline Score run_and_score(const ClockSim& sim, engine::ClockMapper& mapper, const RunOptions& o = {},
                           const std::set<int>& skip_seconds = {}) {
    Score score;
    const std::int64_t t_start = sim.second_mono_ns().front() + o.converged_after_s * hal::kNsPerSecond;
    for (const SimEvent& ev : sim.events()) {
        if (ev.is_pps) {
            mapper.on_pps(hal::PpsEdge{"sim", hal::mono_from_ns(ev.t_mono_ns), 0});
        } else {
            mapper.on_gnss_time(hal::mono_from_ns(ev.t_mono_ns), hal::utc_from_ns(ev.t_utc_ns));
        }
        const auto m = mapper.mapping();
        if (!m || ev.t_mono_ns < t_start) continue;
        for (const double dt : {0.0, o.lookahead_ns}) {
            const std::int64_t q = ev.t_mono_ns + std::llround(dt);
            const auto& mono = sim.second_mono_ns();
            const auto k = static_cast<int>(std::upper_bound(mono.begin(), mono.end(), q) - mono.begin()) - 1;
            if (skip_seconds.contains(k)) continue;
            const std::int64_t base = hal::to_ns(m->to_utc(hal::mono_from_ns(q)));
            const auto truth = sim.truth_utc_rel_ns(q, base);
            if (!truth) continue;
            score.add(-*truth, m->sigma_at_ns(hal::mono_from_ns(q)));
        }
    }
    return score;
}

// Successive epochs of one run share their error, so honesty is judged on
// several seeded runs pooled; `make` turns a seed into a scenario.
template <class MakeSim, class MakeMapper>
Score run_seeds(int n_seeds, std::uint64_t first_seed, MakeSim make, MakeMapper make_mapper,
                const RunOptions& o = {}) {
    Score pooled;
    for (int i = 0; i < n_seeds; ++i) {
        const ClockSim sim(make(first_seed + static_cast<std::uint64_t>(i)));
        engine::ClockMapper mapper = make_mapper();
        const Score s = run_and_score(sim, mapper, o);
        pooled.n += s.n;
        pooled.within_3sigma += s.within_3sigma;
        pooled.sum_err2_ns2 += s.sum_err2_ns2;
        pooled.sum_nees += s.sum_nees;
        pooled.sum_sigma_ns += s.sum_sigma_ns;
        pooled.max_abs_err_ns = std::max(pooled.max_abs_err_ns, s.max_abs_err_ns);
    }
    return pooled;
}

inline void print_figures(const std::string& name, double jitter_ns, const Score& s) {
    std::printf("[time-figures] %-34s jitter %10.1f ns  rms err %12.2f ns  mean sigma %12.2f ns  "
                "within 3 sigma %6.2f %%  mean NEES %5.2f  n %d\n",
                name.c_str(), jitter_ns, s.rms_ns(), s.mean_sigma_ns(), 100.0 * s.share_3sigma(),
                s.mean_nees(), s.n);
}

}  // namespace seampos::test
