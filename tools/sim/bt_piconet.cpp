#include "tools/sim/bt_piconet.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "tools/sim/bt_errors.hpp"
#include "tools/sim/random.hpp"

namespace seampos::sim::bt {
namespace {

constexpr std::int64_t kSlotNs = 625'000;
constexpr std::int64_t kBdAddrReadNs = 10'000'000;   // host reads its own address at start-up
constexpr std::int64_t kFirstEpochNs = 50'000'000;   // first link check / POLL round
constexpr std::int64_t kRoleSwitchNs = 1'000'000;    // role switches 1 ms into an epoch
constexpr std::int64_t kPollStartNs = 2'000'000;     // first POLL 2 ms into an epoch
constexpr std::int64_t kHostReadOffsetNs = 300'000'000;
constexpr std::int64_t kMemberStaggerNs = 10'000'000;
constexpr std::int64_t kCommandGapNs = 50'000;       // host sends its next command
constexpr std::int64_t kEpochTailNs = 30'000'000;    // an epoch's traffic fits in this
constexpr std::int64_t kClockTickNs = 312'500;
constexpr double kClockPpm = 20.0;

struct Link {
    std::size_t a = 0;  // member indices, a < b
    std::size_t b = 0;
    bool up = false;
    std::uint16_t handle_a = 0;
    std::uint16_t handle_b = 0;
    std::size_t master = 0;
    std::size_t other(std::size_t m) const { return m == a ? b : a; }
    std::uint16_t handle(std::size_t m) const { return m == a ? handle_a : handle_b; }
    bool has(std::size_t m) const { return m == a || m == b; }
};

std::uint32_t saturate_u32(double v) {
    if (!(v > 0.0)) return 0;
    if (v >= 4294967295.0) return std::numeric_limits<std::uint32_t>::max();
    return static_cast<std::uint32_t>(std::llround(v));
}

class Simulation {
public:
    Simulation(const PiconetConfig& config, const BtEnvironment& env);
    PiconetTrace run();

private:
    std::size_t m_count() const { return cfg_.members.size(); }
    Rng& stream(std::vector<Rng>& rngs, std::size_t reporter, std::size_t peer) {
        return rngs[reporter * m_count() + peer];
    }
    std::vector<Rng> make_streams(const char* name) const;
    void emit(std::size_t member, std::int64_t t_ns, Bytes h4);
    std::int64_t command(std::size_t member, std::int64_t t_ns, Bytes cmd, Bytes complete);
    Eigen::Vector3d pos(std::size_t member, std::int64_t t_ns) const;
    double rx_dbm(const Link& link, std::int64_t t_ns) const;
    void update_links(std::int64_t t_ns);
    void connect(Link& link, std::int64_t t_ns);
    void disconnect(Link& link, std::int64_t t_ns);
    bool linked(std::size_t x, std::size_t y) const;
    std::size_t choose_master();
    void switch_roles(std::size_t master, std::int64_t t_ns);
    void poll(std::size_t master, std::int64_t t_ns);
    RangingReport measure(const Link& link, std::size_t reporter, std::int64_t t1_ns);
    void host_reads(std::size_t member, std::int64_t t_ns);

    const PiconetConfig& cfg_;
    const BtEnvironment& env_;
    PiconetTrace trace_;
    std::vector<Link> links_;
    std::vector<std::uint16_t> next_handle_;
    std::vector<std::uint32_t> sequence_;
    std::vector<Rng> range_rng_, rssi_rng_, read_rssi_rng_;
    std::size_t master_ = 0;
    std::deque<std::size_t> rotation_;                       // SMSR: masters still to come
    std::vector<std::pair<int, std::size_t>> master0_rssi_;  // (-rssi, peer) from member 0's round
};

Simulation::Simulation(const PiconetConfig& config, const BtEnvironment& env)
    : cfg_(config), env_(env), next_handle_(config.members.size(), 0x0001),
      sequence_(config.members.size(), 0) {
    trace_.packets.resize(m_count());
    // SMSR needs every pair linked (each master ranges to all); without it the
    // piconet is the classic star around the first member.
    for (std::size_t a = 0; a < m_count(); ++a) {
        for (std::size_t b = a + 1; b < m_count(); ++b) {
            if (cfg_.spec.smsr || a == 0) links_.push_back(Link{a, b, false, 0, 0, a});
        }
    }
    range_rng_ = make_streams("bt.range");
    rssi_rng_ = make_streams("bt.rssi");
    read_rssi_rng_ = make_streams("bt.read_rssi");
}

std::vector<Rng> Simulation::make_streams(const char* name) const {
    std::vector<Rng> rngs;
    rngs.reserve(m_count() * m_count());
    for (const auto& r : cfg_.members) {
        for (const auto& p : cfg_.members) {
            rngs.push_back(make_rng(cfg_.seed, name, (r.device << 20) | p.device));
        }
    }
    return rngs;
}

void Simulation::emit(std::size_t member, std::int64_t t_ns, Bytes h4) {
    trace_.packets[member].push_back(TimedPacket{t_ns, std::move(h4)});
}

// A host command and its Command Complete; returns when the host may send the next.
std::int64_t Simulation::command(std::size_t member, std::int64_t t_ns, Bytes cmd, Bytes complete) {
    emit(member, t_ns, std::move(cmd));
    emit(member, t_ns + cfg_.spec.hci_latency_ns, std::move(complete));
    return t_ns + cfg_.spec.hci_latency_ns + kCommandGapNs;
}

Eigen::Vector3d Simulation::pos(std::size_t member, std::int64_t t_ns) const {
    return env_.position_m(cfg_.members[member].device, std::clamp<std::int64_t>(t_ns, 0, env_.duration_ns()));
}

double Simulation::rx_dbm(const Link& link, std::int64_t t_ns) const {
    return cfg_.spec.tx_power_dbm - env_.path_loss_db(pos(link.a, t_ns), pos(link.b, t_ns), cfg_.spec.freq_mhz);
}

void Simulation::update_links(std::int64_t t_ns) {
    for (Link& link : links_) {
        const double rx = rx_dbm(link, t_ns);
        if (link.up && rx < cfg_.spec.sensitivity_dbm) {
            disconnect(link, t_ns);
        } else if (!link.up && rx >= cfg_.spec.sensitivity_dbm + cfg_.spec.link_hysteresis_db) {
            connect(link, t_ns);
        }
    }
}

void Simulation::connect(Link& link, std::int64_t t_ns) {
    link.up = true;
    link.handle_a = next_handle_[link.a]++;
    link.handle_b = next_handle_[link.b]++;
    // The current master pages (and so is master of) its new links; otherwise the lower member.
    link.master = link.has(master_) ? master_ : link.a;
    for (const std::size_t m : {link.a, link.b}) {
        const std::size_t o = link.other(m);
        emit(m, t_ns, evt_connection_complete(link.handle(m), cfg_.members[o].addr));
        const std::uint8_t role = link.master == m ? kRoleMaster : kRoleSlave;
        command(m, t_ns + kCommandGapNs, cmd_role_discovery(link.handle(m)),
                evt_cc_role_discovery(link.handle(m), role));
    }
}

void Simulation::disconnect(Link& link, std::int64_t t_ns) {
    link.up = false;
    ++trace_.disconnections;
    emit(link.a, t_ns, evt_disconnection_complete(link.handle_a, kReasonConnectionTimeout));
    emit(link.b, t_ns, evt_disconnection_complete(link.handle_b, kReasonConnectionTimeout));
}

bool Simulation::linked(std::size_t x, std::size_t y) const {
    return std::any_of(links_.begin(), links_.end(),
                       [&](const Link& l) { return l.up && l.has(x) && l.has(y); });
}

// SMSR (thesis §5.4.1.2): member 0 is master, then each peer it heard, strongest
// RSSI first, then member 0 again. Peers that lost their link to member 0 are skipped.
std::size_t Simulation::choose_master() {
    if (!cfg_.spec.smsr) return 0;
    while (!rotation_.empty() && !linked(0, rotation_.front())) rotation_.pop_front();
    if (rotation_.empty()) return 0;
    const std::size_t next = rotation_.front();
    rotation_.pop_front();
    return next;
}

void Simulation::switch_roles(std::size_t master, std::int64_t t_ns) {
    for (Link& link : links_) {
        if (!link.up || !link.has(master) || link.master == master) continue;
        const std::size_t o = link.other(master);
        link.master = master;
        ++trace_.role_changes;
        emit(master, t_ns, evt_role_change(cfg_.members[o].addr, kRoleMaster));
        emit(o, t_ns, evt_role_change(cfg_.members[master].addr, kRoleSlave));
    }
}

void Simulation::poll(std::size_t master, std::int64_t t_ns) {
    std::vector<const Link*> mine;
    for (const Link& link : links_) {
        if (link.up && link.has(master)) mine.push_back(&link);
    }
    std::sort(mine.begin(), mine.end(),
              [&](const Link* x, const Link* y) { return x->other(master) < y->other(master); });
    if (master == 0) master0_rssi_.clear();
    std::int64_t t1 = t_ns + kPollStartNs;
    for (const Link* link : mine) {
        const RangingReport r = measure(*link, master, t1);
        const std::int64_t t3 = t1 + kSlotNs + cfg_.spec.processing_delay_ns;
        emit(master, t3 + cfg_.spec.hci_latency_ns, evt_ranging_report(r));
        if (master == 0) master0_rssi_.emplace_back(-r.rssi_dbm, link->other(master));
        t1 += 2 * kSlotNs;  // each POLL in its own master slot, the NULL in the next slot
    }
    if (master == 0 && cfg_.spec.smsr) {
        std::sort(master0_rssi_.begin(), master0_rssi_.end());
        rotation_.clear();
        for (const auto& [neg_rssi, peer] : master0_rssi_) rotation_.push_back(peer);
    }
}

RangingReport Simulation::measure(const Link& link, std::size_t reporter, std::int64_t t1_ns) {
    const std::size_t peer = link.other(reporter);
    const Eigen::Vector3d a = pos(reporter, t1_ns);
    const Eigen::Vector3d b = pos(peer, t1_ns);
    const double d = (a - b).norm();
    const int walls = env_.walls_between(a, b);
    const double rx = cfg_.spec.tx_power_dbm - env_.path_loss_db(a, b, cfg_.spec.freq_mhz);
    const bool realistic = cfg_.model == ErrorModel::Realistic;
    const double rssi_sigma = realistic ? cfg_.spec.realistic_rssi_sigma_db : cfg_.spec.rssi_sigma_db;

    RangingReport r;
    r.peer = cfg_.members[peer].addr;
    r.handle = link.handle(reporter);
    r.role = kRoleMaster;
    r.sequence = sequence_[reporter]++;
    r.rssi_dbm = measured_rssi_dbm(rx, rssi_sigma, stream(rssi_rng_, reporter, peer));
    Rng& rng = stream(range_rng_, reporter, peer);
    double measured = 0.0;
    double sigma = 0.0;
    if (!realistic) {
        // Thesis hop-sync: T3 = T1 + slot + processing + TOF, all GNSS ns.
        sigma = hop_sync_sigma_m(cfg_.spec, d, walls);
        const std::int64_t tof_ns = std::llround((d + sigma * standard_normal(rng)) / kSpeedOfLightMps * 1e9);
        r.method = RangingMethod::HopSync;
        r.t1_gnss_ns = env_.utc_ns(t1_ns);
        r.t3_gnss_ns = r.t1_gnss_ns + kSlotNs + cfg_.spec.processing_delay_ns + tof_ns;
        r.processing_delay_ns = static_cast<std::uint32_t>(cfg_.spec.processing_delay_ns);
        r.tof_half_ns = static_cast<std::int32_t>(2 * tof_ns);
        measured = static_cast<double>(tof_ns) * 1e-9 * kSpeedOfLightMps;
    } else if (cfg_.spec.realistic_ranging == "cs") {
        // LE Channel Sounding-like: a one-way ToF in 0.5 ns units, no GNSS-timed stamps.
        sigma = cfg_.spec.cs_sigma_m;
        const double m = d + cs_bias_m(cfg_.spec, walls) + sigma * standard_normal(rng);
        r.method = RangingMethod::LeCsRoundTrip;
        r.slot_ns = 0;
        r.tof_half_ns = static_cast<std::int32_t>(std::llround(m / kSpeedOfLightMps * 2e9));
        measured = r.tof_half_ns * 0.5e-9 * kSpeedOfLightMps;
    } else {
        const double n = cfg_.spec.rssi_path_loss_exponent;
        measured = rssi_range_m(cfg_.spec.tx_power_dbm, r.rssi_dbm, cfg_.ref_loss_1m_db, n);
        sigma = rssi_range_sigma_m(measured, rssi_sigma, n);
        r.method = RangingMethod::RssiOnly;
        r.slot_ns = 0;
    }
    r.range_mm = static_cast<std::int32_t>(std::llround(measured * 1000.0));
    // The reported variance is what the device itself could compute: the model at the
    // measured range, without the wall count it cannot know.
    const double reported_sigma = realistic ? sigma : hop_sync_sigma_m(cfg_.spec, std::abs(measured), 0);
    r.variance_cm2 = saturate_u32(reported_sigma * reported_sigma * 1e4);
    trace_.ranges.push_back(RangeTruth{reporter, peer, t1_ns, d, measured, sigma, walls});
    return r;
}

void Simulation::host_reads(std::size_t member, std::int64_t t_ns) {
    const std::uint64_t seed = cfg_.seed;
    const std::int64_t lat = cfg_.spec.hci_latency_ns;
    std::int64_t t = command(member, t_ns, cmd_read_clock(0, 0),
                             evt_cc_read_clock(0, native_clock(seed, cfg_.members[member].device, t_ns + lat), 0));
    for (const Link& link : links_) {
        if (!link.up || !link.has(member)) continue;
        const std::uint16_t h = link.handle(member);
        // The piconet clock is the link master's native clock; a slave's estimate is within one tick.
        const std::uint32_t clk = native_clock(seed, cfg_.members[link.master].device, t + lat);
        t = command(member, t, cmd_read_clock(h, 1), evt_cc_read_clock(h, clk, link.master == member ? 0 : 1));
        const double sigma = cfg_.model == ErrorModel::Realistic ? cfg_.spec.realistic_rssi_sigma_db
                                                                 : cfg_.spec.rssi_sigma_db;
        const std::int8_t rssi =
            measured_rssi_dbm(rx_dbm(link, t + lat), sigma, stream(read_rssi_rng_, member, link.other(member)));
        t = command(member, t, cmd_read_rssi(h), evt_cc_read_rssi(h, rssi));
    }
}

PiconetTrace Simulation::run() {
    for (std::size_t m = 0; m < m_count(); ++m) {
        command(m, kBdAddrReadNs, cmd_read_bd_addr(), evt_cc_read_bd_addr(cfg_.members[m].addr));
    }
    const std::int64_t epoch_ns = cfg_.spec.poll_interval_slots * kSlotNs;
    const auto read_ns = static_cast<std::int64_t>(std::llround(cfg_.spec.host_read_interval_s * 1e9));
    std::int64_t next_read = kFirstEpochNs + kHostReadOffsetNs;
    for (std::int64_t t = kFirstEpochNs; t + kEpochTailNs <= env_.duration_ns(); t += epoch_ns) {
        update_links(t);
        const std::size_t master = choose_master();
        switch_roles(master, t + kRoleSwitchNs);  // no-op while the master keeps its role
        master_ = master;
        poll(master, t);
        for (; next_read < t + epoch_ns && next_read + kEpochTailNs <= env_.duration_ns(); next_read += read_ns) {
            for (std::size_t m = 0; m < m_count(); ++m) {
                host_reads(m, next_read + static_cast<std::int64_t>(m) * kMemberStaggerNs);
            }
        }
    }
    for (auto& packets : trace_.packets) {
        std::stable_sort(packets.begin(), packets.end(),
                         [](const TimedPacket& x, const TimedPacket& y) { return x.t_ns < y.t_ns; });
    }
    return std::move(trace_);
}

}  // namespace

PiconetTrace simulate_piconet(const PiconetConfig& config, const BtEnvironment& env) {
    return Simulation(config, env).run();
}

std::uint32_t native_clock(std::uint64_t seed, std::size_t device, std::int64_t t_ns) {
    Rng rng = make_rng(seed, "bt.clock", device);
    const std::uint64_t offset = rng() & 0x0FFFFFFFu;
    const double ppm = (2.0 * uniform01(rng) - 1.0) * kClockPpm;
    const std::int64_t t_local = t_ns + std::llround(static_cast<double>(t_ns) * ppm * 1e-6);
    const auto ticks = static_cast<std::uint64_t>(std::max<std::int64_t>(t_local, 0) / kClockTickNs);
    return static_cast<std::uint32_t>((offset + ticks) & 0x0FFFFFFFu);
}

}  // namespace seampos::sim::bt
