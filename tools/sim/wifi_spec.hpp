// Simulator settings of one source, from its scenario table (see scenario_parse.hpp).
// Plain data, owned by the module that simulates the source.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"

namespace seampos::sim {

// Power-law clock noise: one-sided PSD of fractional frequency
// S_y(f) = h2 f^2 + h1 f + h0 + hm1 f^-1 + hm2 f^-2 (IEEE 1139 convention, the
// one the Allan-variance formulas of thesis Table 3-1 use). Defaults: Table 3-1.
struct ClockNoiseH {
    double h2 = 3e-14;   // white phase
    double h1 = 3e-12;   // flicker phase
    double h0 = 1e-12;   // white frequency
    double hm1 = 5e-11;  // flicker frequency
    double hm2 = 7e-14;  // random-walk frequency
    double scale = 1.0;  // multiplies every h (docs/sim-wifi.md: the literal values are ppm-class)
};

// ---- WiFi beacons (owned by wifi_sim; docs/sim-wifi.md) ----------------------
struct WifiSpec {
    bool enabled = false;  // the [wifi] table's `enabled`, true when the table exists
    double sensitivity_dbm = -90.0;        // a beacon whose RSSI is below is lost
    double rssi_sigma_db = 4.0;            // log-normal shadowing (thesis §2: HW varies ±4 dB)
    std::string time_reference = "gnss";   // "gnss" | "network" (the thesis's baseline)
    double gnss_time_sigma_ns = 6.0;       // receive-time error with GNSS time (§3.2.3: ±6 ns)
    double network_time_sigma_ns = 58.7;   // with network time (§3.5.2: 17.6 m / c)
    ClockNoiseH clock_noise;               // AP clock drift (DWC, eq 3.3)
    double tsf_start_max_s = 86400.0 * 30; // AP TSF at scenario start: uniform in [0, this)
    // The AP clocks' relation to UTC (docs/sim-wifi.md "Synced AP clocks"). "free": each
    // counts from its own power-up at its clock_offset_ppm. "synced": set to UTC at t = 0
    // and every ap_resync_s (0: at the start only), rate error removed, each setting off by
    // N(0, ap_sync_sigma_ns); the DWC noise runs between settings (thesis §4.5.3).
    std::string ap_clock = "free";
    double ap_resync_s = 0.0;
    double ap_sync_sigma_ns = 0.0;
    // What a synced AP is set to. "utc": UTC, each setting its own N(0, ap_sync_sigma_ns)
    // (GNSS time). "reference-ap": the thesis's Net-time (§4.5.3), one reference WAP's
    // clock for all APs, off UTC by one static N(0, ap_sync_sigma_ns) and its DWC drift.
    std::string ap_sync_source = "utc";
    double host_latency_us = 45.0;         // pcap time after the end of the frame: |N(0, this)|
    bool channel_access = true;            // DIFS + random backoff before each beacon (802.11b DCF)
    std::map<int, double> channel_freq_mhz;  // overrides of the standard channel -> MHz plan
    // 802.11mc FTM ranging (owned by wifi_ftm; docs/sim-wifi.md "FTM").
    bool ftm = false;                      // each device ranges every AP it hears (ftm.pcap)
    double ftm_interval_s = 1.0;           // one session per device per interval
    double ftm_bias_min_m = 1.8;           // per (device, AP) constant bias: uniform in [min, max]
    double ftm_bias_max_m = 2.4;           //   (ftm-dataset: +1.8 .. +2.4 m mean error)
    double ftm_sigma_m = 0.2;              // white noise of one reported range (dataset LOS SD)
    double ftm_nlos_thin_m = 0.4;          // mean NLOS excess per thin wall crossed (exponential)
    double ftm_nlos_thick_m = 0.8;         // mean NLOS excess per thick wall crossed
};

// Synced APs that all follow one reference clock (the thesis's Net-time).
inline bool follows_reference_clock(const WifiSpec& w) {
    return w.ap_clock == "synced" && w.ap_sync_source == "reference-ap";
}

}  // namespace seampos::sim
