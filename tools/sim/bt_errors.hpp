// Error models of the Bluetooth simulator: hop-sync ranges fitted to thesis
// Table 5-1, LE Channel Sounding-like round trips, RSSI and RSSI-only ranges.
// docs/sim-bt.md derives each model and its defaults.
#pragma once

#include <cstdint>

#include "hal/units.hpp"
#include "tools/sim/bt_spec.hpp"
#include "tools/sim/random.hpp"

namespace seampos::sim::bt {

using hal::kSpeedOfLightMps;

// Standard normal deviate by Box-Muller on the raw 64-bit draws, so every
// platform gives the same numbers (std::normal_distribution does not promise that).
double standard_normal(Rng& rng);
double uniform01(Rng& rng);  // [0, 1), 53 bits

// Thesis model: sigma(d) = sqrt(s0^2 + (k d)^2) + walls * per_wall.
double hop_sync_sigma_m(const BtSpec& spec, double true_range_m, int walls);
// Realistic CS: true + NLOS bias, Gaussian spread; the caller quantises to 0.5 ns.
double cs_bias_m(const BtSpec& spec, int walls);

// A received signal strength as HCI_Read_RSSI reports it: rx power plus
// Gaussian noise clipped at 2 sigma, rounded to whole dB, within int8.
std::int8_t measured_rssi_dbm(double rx_dbm, double sigma_db, Rng& rng);

// RSSI-only ranging: invert L = ref_loss_1m_db + 10 n log10(d) (no walls known).
double rssi_range_m(double tx_dbm, double rssi_dbm, double ref_loss_1m_db, double exponent);
// 1-sigma of that range for an RSSI sigma: d ln(10) sigma_db / (10 n).
double rssi_range_sigma_m(double range_m, double sigma_db, double exponent);

}  // namespace seampos::sim::bt
