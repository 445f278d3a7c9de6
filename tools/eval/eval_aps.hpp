// AP-location scoring (docs/eval.md "Access points"): the engines' AP maps
// sampled once per whole UTC second per device, each located AP's horizontal
// error against aps.csv beside the locator's own Cramér-Rao bound at the true
// AP position; and the Cramér-Rao bound of a WiFi device fix (TOA from the true
// AP positions with the recording's timing σ).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hal/wifi.hpp"
#include "tools/eval/eval_truth.hpp"

namespace seampos::sim {
struct Scenario;
}

namespace seampos::eval {

// Upper-cased copy: aps.csv's BSSIDs (the scenario's text, either case) are
// compared with hal::to_string's case-insensitively.
std::string upper(std::string s);

// One located AP in one device's engine at one whole UTC second.
struct ApSample {
    std::string device;
    std::int64_t t_utc_ns = 0;              // the whole second sampled
    std::string bssid;                      // hal::to_string
    Eigen::Vector3d est_enu_m = Eigen::Vector3d::Zero();
    std::optional<double> bound_m;          // ApLocator::position_bound_m(true position)
};

// Per-AP figures over its samples (every device, every second it was located).
struct ApRow {
    std::string bssid;
    Eigen::Vector3d true_enu_m = Eigen::Vector3d::Zero();
    std::optional<Eigen::Vector3d> est_enu_m;  // the latest sample (ties: first device)
    std::optional<double> final_error_m;       // mean over devices of their last sample's error
    std::optional<double> mean_m, std_m, rmse_m;
    std::optional<double> first_location_s;    // first sample (any device) − recording start
    std::optional<double> crlb_rms_m;          // sqrt(mean bound²) over samples with a bound
    std::optional<double> crlb_ratio;          // RMSE over those samples / crlb_rms_m
    std::size_t samples = 0;
    std::size_t bound_samples = 0;
    std::vector<std::string> devices;          // that located it, sorted
};

// Over every (device, AP, second) sample of APs in aps.csv.
struct ApOverall {
    std::optional<double> ap_error_mean_m, ap_error_std_m, ap_error_rmse_m, ap_error_max_m;
    std::optional<double> ap_crlb_m, ap_crlb_ratio;
    std::size_t samples = 0;
    std::size_t bound_samples = 0;
    std::size_t located = 0;   // APs of aps.csv with at least one sample
    std::size_t aps = 0;       // APs in aps.csv
    std::size_t unknown_samples = 0;  // samples of APs not in aps.csv (not scored)
};

struct ApMetrics {
    std::vector<ApRow> rows;  // aps.csv order
    ApOverall overall;
};

// The thesis's Table 4-1 statistic: one final estimate per AP (ApRow::
// final_error_m), mean and sample std over the APs of aps.csv, every AP with
// an estimate counted whether or not it counts as located; `solved` of `aps`
// have one (the availability beside it). The within-run std over (device, AP,
// second) samples is ApOverall's.
struct ApFinal {
    std::optional<double> ap_error_mean_m, ap_error_std_m, ap_error_rmse_m, ap_error_max_m;
    std::vector<std::optional<double>> errors_m;  // per AP, aps.csv order; empty: no estimate
    std::size_t solved = 0;
    std::size_t aps = 0;
};
ApFinal ap_final(const ApMetrics& estimates);
nlohmann::json to_json(const ApFinal& f);

// t0_ns: the recording's first truth time (for first_location_s).
ApMetrics ap_metrics(const std::vector<ApSample>& samples, const std::vector<ApTruth>& aps,
                     std::int64_t t0_ns);
nlohmann::json to_json(const ApRow& r);
nlohmann::json to_json(const ApOverall& o);

// The Table 4-1 test a thesis row asks for: N of "test N" (1-4) in its label.
std::optional<int> thesis_test_of(const std::string& label);

// One beacon a device heard shortly before a WiFi fix.
struct HeardBeacon {
    std::string bssid;             // hal::to_string
    std::optional<int> freq_mhz;
    bool ftm = false;              // an 802.11mc FTM range rather than a beacon TOA
    std::optional<hal::ApTsfTime> t_tx_ap;   // the beacon's transmit time in the AP's clock
};

// 1σ of one beacon's TOA as a range (m), from the recording's scenario:
//   thesis model: c·√(σ_ref² + (1 ns)²/12), σ_ref = gnss_time_sigma_ns or
//     network_time_sigma_ns by [wifi] time_reference, the transmit time the
//     vendor IE's (ns resolution);
//   realistic: c·√(A² + 2·(1 µs)²/12), A = 22 µs (2.4 GHz) / 8 µs (5 GHz) the
//     radiotap accuracy, both ends quantised to 1 µs.
// Not included: the AP clock-sync error and the AP position error (docs/eval.md).
double beacon_range_sigma_m(const sim::Scenario& scenario, std::optional<int> freq_mhz);

// CRLB (horizontal RMSE) of a fix from these beacons (and FTM ranges) at the
// true device position: one TOA row per beacon from the true AP position
// (aps.csv) with beacon_range_sigma_m, one per FTM range with the scenario's
// ftm_sigma_m (its per-pair bias taken as known: a lower bound); with_bias
// adds a device clock-bias column. APs not in `ap_truth` carry nothing.
// With UTC-synced AP clocks ([wifi] ap_clock = "synced") each AP's beacons of
// one clock setting (by their transmit time) make one row that adds that
// setting's error, common to them; when they all follow one reference clock
// (ap_sync_source = "reference-ap") its error is common to every beacon.
// Empty when unbounded.
std::optional<double> wifi_fix_bound(const std::vector<HeardBeacon>& heard,
                                     const std::map<std::string, Eigen::Vector3d>& ap_truth,
                                     const Eigen::Vector3d& device_true_m, const sim::Scenario& scenario,
                                     bool with_bias);

}  // namespace seampos::eval
