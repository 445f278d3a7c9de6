#include "tools/sim/bt_sim.hpp"

#include <cmath>
#include <fstream>

#include "tools/sim/bt_hci.hpp"

namespace seampos::sim {
namespace {

// The World seen through the interface the piconet model needs.
class WorldEnvironment final : public bt::BtEnvironment {
public:
    explicit WorldEnvironment(const World& world) : world_(world) {}
    std::int64_t duration_ns() const override { return world_.duration_ns(); }
    Eigen::Vector3d position_m(std::size_t device, std::int64_t t_ns) const override {
        return world_.state(device, t_ns).position_m;
    }
    double path_loss_db(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double f_mhz) const override {
        return world_.path_loss_db(a, b, f_mhz);
    }
    int walls_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const override {
        const WallCount w = world_.walls_between(a.head<2>(), b.head<2>());
        return w.thick + w.thin;
    }
    std::int64_t utc_ns(std::int64_t t_ns) const override { return world_.utc_ns(t_ns); }

private:
    const World& world_;
};

std::size_t find_device(const Scenario& s, const std::string& id) {
    for (std::size_t i = 0; i < s.devices.size(); ++i) {
        if (s.devices[i].id == id) return i;
    }
    throw ScenarioError(s.file.string() + ": bt.piconets: unknown device '" + id + "'");
}

// Piconets as device indices. Devices without Bluetooth drop out; with no
// piconets given, all Bluetooth devices form one (in scenario order).
std::vector<std::vector<std::size_t>> resolve_piconets(const Scenario& s) {
    std::vector<std::vector<std::string>> named = s.bt.piconets;
    if (named.empty()) {
        named.emplace_back();
        for (const auto& d : s.devices) {
            if (d.has_bt) named.back().push_back(d.id);
        }
        if (named.back().size() > 8) {
            throw ScenarioError(s.file.string() + ": bt.piconets: " + std::to_string(named.back().size()) +
                                " Bluetooth devices do not fit one piconet (8); list the piconets");
        }
    }
    std::vector<std::vector<std::size_t>> out;
    for (const auto& ids : named) {
        std::vector<std::size_t> members;
        for (const auto& id : ids) {
            const std::size_t i = find_device(s, id);
            if (s.devices[i].has_bt) members.push_back(i);
        }
        if (members.size() > 8) throw ScenarioError(s.file.string() + ": bt.piconets: more than 8 devices");
        if (members.size() >= 2) out.push_back(std::move(members));
    }
    return out;
}

}  // namespace

BtSimulator::BtSimulator(const World& world, ErrorModel model)
    : world_(world), model_(model), assignment_(world.device_count()), addr_(world.device_count()) {
    const Scenario& s = world.scenario();
    for (std::size_t i = 0; i < s.devices.size(); ++i) {
        const auto addr = hal::BdAddr::parse(s.devices[i].bd_addr);
        if (!addr && s.bt.enabled && s.devices[i].has_bt) {
            throw ScenarioError(s.file.string() + ": device '" + s.devices[i].id + "': bd_addr '" +
                                s.devices[i].bd_addr + "' is not XX:XX:XX:XX:XX:XX");
        }
        if (addr) addr_[i] = *addr;
    }
    if (!s.bt.enabled) return;
    piconets_ = resolve_piconets(s);
    for (std::size_t p = 0; p < piconets_.size(); ++p) {
        for (std::size_t m = 0; m < piconets_[p].size(); ++m) assignment_[piconets_[p][m]] = {p, m, true};
    }
}

bt::PiconetTrace BtSimulator::simulate(std::size_t piconet) const {
    const Scenario& s = world_.scenario();
    bt::PiconetConfig config;
    for (const std::size_t d : piconets_.at(piconet)) config.members.push_back({d, addr_[d]});
    config.spec = s.bt;
    config.model = model_;
    config.seed = world_.seed();
    // RSSI-only ranges invert the outdoor budget (World: free space, L_c only through walls).
    config.ref_loss_1m_db = 20.0 * std::log10(s.bt.freq_mhz) - 27.56;
    const WorldEnvironment env(world_);
    return bt::simulate_piconet(config, env);
}

std::vector<StreamWritten> BtSimulator::write_device(std::size_t device, const std::filesystem::path& device_dir) {
    const Scenario& s = world_.scenario();
    if (!s.bt.enabled || !s.devices.at(device).has_bt) return {};
    bt::Bytes file;
    bt::append_btsnoop_header(file);
    StreamWritten out{"bt.btsnoop", 0, 0};
    auto append = [&](std::int64_t t_ns, const bt::Bytes& h4) {
        bt::append_btsnoop_record(file, world_.mono_ns(device, t_ns), h4);
        ++out.records;
    };
    const Assignment a = assignment_[device];
    if (!a.assigned) {
        // Alone: the host still reads its controller's address at start-up.
        append(10'000'000, bt::cmd_read_bd_addr());
        append(10'000'000 + s.bt.hci_latency_ns, bt::evt_cc_read_bd_addr(addr_[device]));
    } else {
        if (!cache_.contains(a.piconet)) cache_.emplace(a.piconet, simulate(a.piconet));
        for (const bt::TimedPacket& p : cache_[a.piconet].packets[a.member]) append(p.t_ns, p.h4);
        cache_[a.piconet].packets[a.member].clear();
        if (++written_[a.piconet] == piconets_[a.piconet].size()) cache_.erase(a.piconet);
    }
    std::filesystem::create_directories(device_dir);
    std::ofstream f(device_dir / "bt.btsnoop", std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
    if (!f) throw std::runtime_error((device_dir / "bt.btsnoop").string() + ": write failed");
    out.bytes = file.size();
    return {out};
}

}  // namespace seampos::sim
