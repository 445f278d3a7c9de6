// Simulator settings of one source, from its scenario table (see scenario_parse.hpp).
// Plain data, owned by the module that simulates the source. docs/sim-bt.md
// documents every key, its default and where the default comes from.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"

namespace seampos::sim {

// ---- Bluetooth (owned by bt_sim) ---------------------------------------------
struct BtSpec {
    bool enabled = false;
    std::vector<std::vector<std::string>> piconets;  // device ids; the first is the initial master
    std::map<std::string, double> params;            // unused: every key has its own field below
    bool smsr = true;                                // thesis §5.4.1.2 master/slave role rotation

    // Link budget. Thesis §5.4.2: "BT class 3 ... transmitted power is set to 0.1 Watt"
    // (0.1 W is 20 dBm; the spec's class 3 is 1 mW, the thesis's stated power is used).
    double tx_power_dbm = 20.0;
    double sensitivity_dbm = -105.0;  // chosen (docs/sim-bt.md: links across 3 walls to ~36 m)
    double link_hysteresis_db = 2.0;  // a dropped link returns at sensitivity + this
    double freq_mhz = 2441.0;         // centre of the 79 BR/EDR channels

    // Timing. Thesis §5.4.2: POLL/NULL every 1000 slots = 0.625 s; App B.1: 35 us processing.
    int poll_interval_slots = 1000;
    std::int64_t processing_delay_ns = 35'000;
    double host_read_interval_s = 1.0;   // HCI_Read_Clock / HCI_Read_RSSI per link
    std::int64_t hci_latency_ns = 400'000;  // command -> Command Complete

    // Thesis error model: hop-sync range error N(0, sqrt(s0^2 + (k d)^2)), fitted to Table 5-1.
    double hop_sigma0_m = 1.04;
    double hop_sigma_per_m = 0.0432;
    double hop_sigma_per_wall_m = 0.0;   // not identifiable from Table 5-1 (no wall counts)
    double rssi_sigma_db = 2.0;          // thesis §2: RSS hardware "approximately +-4 dBm" = 2 sigma

    // Realistic error model: LE Channel Sounding-like round-trip ToF (0.5 ns units).
    std::string realistic_ranging = "cs";  // "cs" | "rssi"
    double cs_sigma_m = 0.15;               // vendors claim ~10-20 cm (docs/references.md)
    double cs_nlos_bias_per_wall_m = 0.3;   // chosen: excess path through each wall
    double realistic_rssi_sigma_db = 3.0;   // LE HCI_Read_RSSI "+-6 dB" = 2 sigma
    double rssi_path_loss_exponent = 2.0;   // RSSI-only ranging inverts a log-distance model
};

}  // namespace seampos::sim
