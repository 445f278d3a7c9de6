#include "tools/sim/bt_errors.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace seampos::sim::bt {

double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double standard_normal(Rng& rng) {
    // 1 - u keeps the logarithm's argument in (0, 1]
    const double u1 = 1.0 - uniform01(rng);
    const double u2 = uniform01(rng);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

double hop_sync_sigma_m(const BtSpec& spec, double true_range_m, int walls) {
    const double proportional = spec.hop_sigma_per_m * true_range_m;
    return std::hypot(spec.hop_sigma0_m, proportional) + walls * spec.hop_sigma_per_wall_m;
}

double cs_bias_m(const BtSpec& spec, int walls) { return walls * spec.cs_nlos_bias_per_wall_m; }

std::int8_t measured_rssi_dbm(double rx_dbm, double sigma_db, Rng& rng) {
    const double noise = std::clamp(standard_normal(rng), -2.0, 2.0) * sigma_db;
    const double v = std::clamp(std::round(rx_dbm + noise), -127.0, 20.0);
    return static_cast<std::int8_t>(v);
}

double rssi_range_m(double tx_dbm, double rssi_dbm, double ref_loss_1m_db, double exponent) {
    return std::pow(10.0, (tx_dbm - rssi_dbm - ref_loss_1m_db) / (10.0 * exponent));
}

double rssi_range_sigma_m(double range_m, double sigma_db, double exponent) {
    return range_m * std::numbers::ln10 * sigma_db / (10.0 * exponent);
}

}  // namespace seampos::sim::bt
