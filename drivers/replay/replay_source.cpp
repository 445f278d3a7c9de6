#include "drivers/replay/replay_source.hpp"

#include <cmath>

namespace seampos::drivers::replay {

namespace fs = std::filesystem;

namespace {

const DeviceEntry& pick_device(const Manifest& m, const std::string& wanted, const fs::path& dir) {
    if (m.devices.empty()) {
        throw RecordingError((dir / kManifestFile).string() + ": the recording lists no devices");
    }
    if (wanted.empty()) return m.devices.front();
    if (const DeviceEntry* d = m.find_device(wanted)) return *d;
    std::string names;
    for (const auto& d : m.devices) names += (names.empty() ? "" : ", ") + d.id;
    throw RecordingError((dir / kManifestFile).string() + ": no device \"" + wanted +
                         "\" (the recording has: " + names + ")");
}

void merge_report(ReadReport& into, const ReadReport& from) {
    into.records += from.records;
    into.bad += from.bad;
    for (const auto& b : from.bad_lines) {
        if (into.bad_lines.size() < ReadReport::kMaxKeptBadLines) into.bad_lines.push_back(b);
    }
}

}  // namespace

ReplaySource::ReplaySource(fs::path dir, ReplayOptions options, hal::MeasurementSink& sink)
    : dir_(std::move(dir)), options_(std::move(options)), sink_(sink) {
    if (!options_.fast && !(std::isfinite(options_.rate) && options_.rate > 0.0)) {
        throw RecordingError("replay " + dir_.string() + ": rate must be a positive number");
    }
    if (options_.max_records_per_wake == 0) options_.max_records_per_wake = 1;
    manifest_ = read_manifest(dir_);
    const DeviceEntry& entry = pick_device(manifest_, options_.device, dir_);
    device_ = entry.id;
    if (entry.has_stream(kNmeaFile)) {
        nmea_ = read_nmea_file(dir_ / device_ / kNmeaFile);
        merge_report(report_, nmea_.report);
    }
    if (entry.has_stream(kPpsFile)) {
        ReadReport pps_report;
        pps_ = read_pps_csv(dir_ / device_ / kPpsFile, device_, pps_report);
        merge_report(report_, pps_report);
    }
    if (entry.has_stream(kWifiPcapFile)) {
        try {
            wifi_ = wifi::read_pcap_file(dir_ / device_ / kWifiPcapFile, &wifi_truncated_tail_);
        } catch (const wifi::PcapError& e) {
            throw RecordingError(e.what());
        }
        has_wifi_ = true;
    }
    if (entry.has_stream(kFtmPcapFile)) {
        try {
            // Bad records (not netlink, unparseable, before the family record) are
            // dropped and counted in ftm_counters_; only a non-netlink file throws.
            ftm_ = wifi::nl80211::read_ftm_pcap(dir_ / device_ / kFtmPcapFile, device_, ftm_counters_);
        } catch (const std::runtime_error& e) {
            throw RecordingError(e.what());
        }
        has_ftm_ = true;
    }
    gnss::NmeaStreamOptions nmea_options;
    nmea_options.epoch.initial_date = entry.nmea_initial_date;
    decoder_.emplace(device_, sink_, nmea_options);
    build_timeline();
}

// Merges the files by recorded time; each file keeps its own order. On equal
// times NMEA goes first, then PPS, then WiFi, then FTM.
void ReplaySource::build_timeline() {
    timeline_.reserve(nmea_.records.size() + pps_.size() + wifi_.size() + ftm_.size());
    std::size_t i = 0;
    std::size_t j = 0;
    std::size_t k = 0;
    std::size_t f = 0;
    while (i < nmea_.records.size() || j < pps_.size() || k < wifi_.size() || f < ftm_.size()) {
        std::optional<Item> best;
        const auto consider = [&best](hal::MonoTime t, Stream s, std::size_t index) {
            if (!best || t < best->t) best = Item{t, s, index};
        };
        if (i < nmea_.records.size()) consider(nmea_.records[i].t_rx, Stream::Nmea, i);
        if (j < pps_.size()) consider(pps_[j].t_assert, Stream::Pps, j);
        if (k < wifi_.size()) consider(hal::mono_from_ns(wifi_[k].t_ns), Stream::Wifi, k);
        if (f < ftm_.size()) consider(ftm_[f].t, Stream::Ftm, f);
        timeline_.push_back(*best);
        switch (best->stream) {
            case Stream::Nmea: ++i; break;
            case Stream::Pps: ++j; break;
            case Stream::Wifi: ++k; break;
            case Stream::Ftm: ++f; break;
        }
    }
}

std::string ReplaySource::name() const { return "replay:" + device_; }

void ReplaySource::start(hal::MonoTime now) {
    if (start_real_) return;
    start_real_ = now;
    const hal::MonoTime t = timeline_.empty() ? now : timeline_.front().t;
    sink_.on_measurement(hal::SourceEvent{name(), t, hal::SourceEvent::Kind::Opened, dir_.string()});
}

void ReplaySource::set_paused(bool paused) { paused_ = paused; }

hal::MonoTime ReplaySource::due_time(hal::MonoTime recorded) const {
    const auto since_t0 = (recorded - timeline_.front().t).count();
    const auto scaled = static_cast<std::int64_t>(std::llround(static_cast<double>(since_t0) / options_.rate));
    return *start_real_ + hal::Duration{scaled};
}

std::optional<hal::MonoTime> ReplaySource::wake_at() const {
    if (!start_real_ || finished_ || paused_) return std::nullopt;
    // A deadline already past means "wake me now" to the loop.
    if (options_.fast || next_ >= timeline_.size()) return last_wake_.value_or(*start_real_);
    return due_time(timeline_[next_].t);
}

void ReplaySource::on_wake(hal::MonoTime now) {
    if (!start_real_ || finished_ || paused_) return;
    last_wake_ = now;
    for (std::size_t n = 0; n < options_.max_records_per_wake && next_ < timeline_.size(); ++n) {
        const Item& item = timeline_[next_];
        if (!options_.fast && due_time(item.t) > now) break;
        ++next_;
        emit(item);
    }
    if (next_ >= timeline_.size()) finish();
}

void ReplaySource::emit(const Item& item) {
    switch (item.stream) {
        case Stream::Pps:
            ++pps_edges_;
            sink_.on_measurement(pps_[item.index]);
            return;
        case Stream::Wifi: {
            const wifi::PcapRecord& rec = wifi_[item.index];
            auto beacon = wifi::decode_monitor_frame(rec.data, item.t, device_, wifi_counters_);
            if (beacon) sink_.on_measurement(std::move(*beacon));
            return;
        }
        case Stream::Ftm:
            ++ftm_ranges_emitted_;
            sink_.on_measurement(ftm_[item.index]);
            return;
        case Stream::Nmea: emit_nmea(nmea_.records[item.index]); return;
    }
}

void ReplaySource::emit_nmea(const NmeaRecord& rec) {
    // The live tty driver emits an open epoch after this much silence; so does its replay.
    if (last_nmea_t_ && rec.t_rx - *last_nmea_t_ > kNmeaSilenceFlush) {
        decoder_->flush(*last_nmea_t_ + kNmeaSilenceFlush);
    }
    decoder_->push_line(rec.line, rec.t_rx);
    last_nmea_t_ = rec.t_rx;
}

void ReplaySource::finish() {
    const hal::MonoTime t = timeline_.empty() ? *start_real_ : timeline_.back().t;
    decoder_->flush(last_nmea_t_.value_or(t));
    finished_ = true;
    sink_.on_measurement(hal::SourceEvent{name(), t, hal::SourceEvent::Kind::Finished,
                                          std::to_string(next_) + " records replayed"});
}

hal::Counters ReplaySource::counters() const {
    hal::Counters out{{"records", static_cast<std::uint64_t>(next_), "records replayed"},
                      {"records_total", static_cast<std::uint64_t>(timeline_.size()),
                       "records in the recording for this device"},
                      {"bad_records", report_.bad, "records that did not parse, skipped"},
                      {"pps_edges", pps_edges_, "PPS edges replayed"}};
    for (auto& c : decoder_->counter_list()) out.push_back(std::move(c));
    if (has_wifi_) {
        for (auto& c : wifi::list_counters(wifi_counters_, true)) out.push_back(c);
        out.push_back({"wifi_pcap_truncated_tail", wifi_truncated_tail_ ? 1U : 0U,
                       "1 when wifi.pcap ends inside a record (the frames before it are kept)"});
    }
    if (has_ftm_) {
        const wifi::nl80211::FtmPcapCounters& c = ftm_counters_;
        out.insert(out.end(), {{"ftm_records", c.records, "netlink records read from ftm.pcap"},
                               {"ftm_results", c.results, "FTM result messages among them"},
                               {"ftm_ranges", ftm_ranges_emitted_, "ranges emitted"},
                               {"ftm_ranges_total", c.ranges, "ranges in the file for this device"},
                               {"ftm_failed_peers", c.failed_peers, "per-peer results that carried no range"},
                               {"ftm_bad_records", c.bad_records, "records that did not parse, skipped"}});
    }
    return out;
}

}  // namespace seampos::drivers::replay
