// GNSS time: maps one device's monotonic clock to UTC from PPS edges labelled
// by NMEA time, or from NMEA time alone when there is no PPS (thesis §3.2.3).
//
// A two-state clock Kalman filter estimates the offset (ns) and the rate (ppb)
// of UTC against the device's CLOCK_MONOTONIC. Pure and deterministic: no I/O,
// no clock reads; the same event sequence gives the same mapping, bit for bit.
// See docs/time.md for the model, the conventions and the measured figures.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>

#include "engine/core/clock_mapping.hpp"
#include "engine/core/output.hpp"
#include "engine/estimation/clock_model.hpp"
#include "hal/counter_list.hpp"
#include "hal/measurement.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

// Which edge an NMEA time names.
enum class PpsLabelling : std::uint8_t {
    // The sentence follows its edge (u-blox, MediaTek, most receivers): the PPS
    // edge marks the start of second S and the NMEA that comes after names S.
    NmeaNamesPrecedingEdge,
    // The sentence comes before its edge (some SiRF/Garmin firmwares): it
    // announces second S, and the next edge marks the start of S.
    NmeaNamesFollowingEdge,
};

struct ClockMapperConfig {
    ClockNoise noise;
    PpsLabelling labelling = PpsLabelling::NmeaNamesPrecedingEdge;
    double pps_sigma_ns = 1000.0;  // 1σ jitter of the PPS assert timestamps
    // NMEA latency (receive time minus the time the sentence names): a mean,
    // a constant-but-unknown part (never averaged down) and a per-epoch jitter.
    std::int64_t nmea_latency_mean_ns = 100'000'000;
    double nmea_latency_bias_sigma_ns = 50e6;
    double nmea_latency_jitter_sigma_ns = 30e6;
    double initial_rate_sigma_ppb = 100e3;    // 100 ppm: any crystal is inside this
    double gate_chi2 = 16.0;                  // 1-dof innovation gate (4σ)
    int unlock_after_gated = 5;               // consecutive gated edges → relabel from NMEA
    int step_confirmations = 3;               // NMEA disagreements before a non-leap step
    double label_sigma_max_ns = 50e6;         // above this, edges are not labelled by prediction
    std::int64_t max_edge_pairing_ns = 1'000'000'000;  // NMEA ↔ edge distance for labelling

    bool operator==(const ClockMapperConfig&) const = default;
};

struct ClockCounters {
    std::uint64_t edges = 0;                // PPS edges received
    std::uint64_t edges_doubled = 0;        // second edge within 0.5 s of the previous: dropped
    std::uint64_t edges_missing = 0;        // whole seconds without an edge, inferred from gaps
    std::uint64_t edges_out_of_order = 0;   // earlier than the previous edge: dropped
    std::uint64_t edges_unlabelled = 0;     // never paired with a UTC second: not used
    std::uint64_t nmea = 0;                 // NMEA times received
    std::uint64_t rejected = 0;             // times outside any plausible range: dropped
    std::uint64_t gated = 0;                // innovations over the chi-square gate: rejected
    std::uint64_t labels_inconsistent = 0;  // NMEA named another second than the edge's label
    std::uint64_t steps = 0;                // whole-second label steps applied (leap seconds)
    std::uint64_t unlocks = 0;              // PPS lock lost after consecutive gated edges
};

inline hal::CounterList list_counters(const ClockCounters& c) {
    return {{"edges", c.edges, "PPS edges received"},
            {"edges_doubled", c.edges_doubled, "second edges within 0.5 s of the previous: dropped"},
            {"edges_missing", c.edges_missing, "whole seconds without an edge, inferred from gaps"},
            {"edges_out_of_order", c.edges_out_of_order, "edges earlier than the previous one: dropped"},
            {"edges_unlabelled", c.edges_unlabelled, "edges never paired with a UTC second: not used"},
            {"nmea", c.nmea, "NMEA times received"},
            {"rejected", c.rejected, "times outside any plausible range: dropped"},
            {"gated", c.gated, "edges or NMEA times over the innovation gate: rejected"},
            {"labels_inconsistent", c.labels_inconsistent, "NMEA times naming another second than the edge's label"},
            {"steps", c.steps, "whole-second label steps applied (leap seconds)"},
            {"unlocks", c.unlocks, "PPS locks lost after consecutive gated edges"}};
}

class ClockMapper {
public:
    explicit ClockMapper(ClockMapperConfig config = {});

    // Accepted when the edge updated the mapping; PpsUnlabelled when it is kept
    // for an NMEA time to name; otherwise why it was dropped. The engine hands
    // this on in its output, so callers need not compare counters.
    MeasurementOutcome on_pps(const hal::PpsEdge& edge);
    // t_utc_of_epoch: the time the NMEA epoch names (received some latency later, at t_rx).
    void on_gnss_time(hal::MonoTime t_rx, hal::UtcTime t_utc_of_epoch);

    std::optional<ClockMapping> mapping() const;
    std::optional<MappedTime> to_utc(hal::MonoTime t) const;
    const ClockCounters& counters() const { return counters_; }
    const ClockMapperConfig& config() const { return config_; }

private:
    struct Edge {
        hal::MonoTime t;
        std::optional<std::int64_t> label_s;  // the UTC second it marks
    };
    struct Claim {  // an NMEA time waiting for the edge it names
        hal::MonoTime t_rx;
        std::int64_t label_s;
    };
    enum class Mode : std::uint8_t { None, Nmea, Pps };

    void predict_to(hal::MonoTime t);
    bool update(double innovation_ns, double r_ns2);
    double innovation_ns(hal::UtcTime z_utc) const;
    void fold_offset();
    void start_pps(hal::MonoTime t, std::int64_t label_s);
    void reanchor(hal::MonoTime t, hal::UtcTime anchor_utc, double offset_sigma_ns, Mode mode);
    bool pps_update(hal::MonoTime t, std::int64_t label_s);
    void init_nmea(hal::MonoTime t_rx, hal::UtcTime z_utc);
    void nmea_update(hal::MonoTime t_rx, hal::UtcTime t_utc);
    void count_missing(hal::MonoTime t);
    void check_label(Edge& edge, std::int64_t claimed_s);
    void apply_step(hal::MonoTime t, std::int64_t step_s);
    std::optional<std::int64_t> predicted_label(hal::MonoTime t) const;
    double predicted_sigma_ns(hal::MonoTime t) const;
    Edge* edge_named_by(hal::MonoTime t_rx);
    void note_event(hal::MonoTime t);

    ClockMapperConfig config_;
    ClockCounters counters_;
    Mode mode_ = Mode::None;
    // utc(t_k) = anchor_utc_ + x_(0); the whole part of x_(0) is folded into the
    // anchor after each step so the doubles only ever hold small differences.
    hal::MonoTime t_k_;
    hal::UtcTime anchor_utc_;
    Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
    Eigen::Matrix2d p_ = Eigen::Matrix2d::Zero();
    bool rate_known_ = false;  // x_(1)/p_(1,1) hold an estimate worth keeping on re-init
    std::optional<hal::MonoTime> t_last_event_;
    std::optional<hal::MonoTime> t_prev_edge_;  // last edge not dropped (gated ones too)
    std::deque<Edge> edges_;   // the last few accepted edges
    std::optional<Claim> claim_;
    int consecutive_gated_ = 0;
    std::optional<std::int64_t> pending_step_s_;
    int pending_step_count_ = 0;
    hal::MonoTime pending_step_t_;  // the first edge of the pending disagreement
    std::optional<TimeStep> last_step_;
};

}  // namespace seampos::engine
