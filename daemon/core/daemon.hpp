// seamposd's core: owns the sources, the engine, the client server and the
// recorder, and runs them on one event loop until a signal (or, with
// --wait-client, the end of the replay) stops it.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/apmap/ap_map_sync.hpp"
#include "daemon/socket/client_server.hpp"
#include "daemon/config/config.hpp"
#include "daemon/core/event_loop.hpp"
#include "drivers/replay/recording.hpp"
#include "drivers/replay/replay_source.hpp"
#include "engine/engine.hpp"
#include "hal/source.hpp"

namespace seampos::daemon {

// Re-reads the configuration for SIGHUP (the file plus the same command line).
using ConfigReloader = std::function<Config()>;

class Daemon final : public hal::MeasurementSink, public ClientHandler {
public:
    Daemon(Config config, ConfigReloader reload);
    ~Daemon() override;
    Daemon(const Daemon&) = delete;
    Daemon& operator=(const Daemon&) = delete;

    // Opens everything, serves until told to stop, cleans up. Returns the exit
    // status. Throws (ConfigError, ListenError, RecordingError, ...) when setup fails.
    int run();

    void on_measurement(const hal::Measurement& m) override;

    std::vector<protocol::DeviceInfo> devices() override;
    std::string poll_response() override;
    std::string status_response() override;
    std::string apmap_response() override;
    void on_watch_enabled() override;

private:
    struct SourceSlot {
        std::unique_ptr<hal::Source> source;
        int watched_fd = -1;
    };

    void open_recorder();
    void open_ap_map();
    void ap_map_housekeeping(hal::MonoTime now);
    void open_sources();
    void open_listeners();
    void start_timers();
    void add_source(std::unique_ptr<hal::Source> source);
    void sync_fd(SourceSlot& slot);
    void on_wake_timer();
    void arm_wake_timer();
    void on_housekeeping();
    void on_signal();
    void reload();
    void update_backpressure();
    bool should_exit(hal::MonoTime now);
    void shutdown();
    void add_device(const std::string& id, const std::string& driver);
    void publish_pps(const hal::PpsEdge& edge, engine::MeasurementOutcome outcome);
    void publish_epoch(const hal::GnssFix& g, const std::optional<engine::Fix>& fix);
    void publish_tpv(const engine::Fix& fix);
    std::optional<protocol::ApMapStatus> ap_map_status() const;
    std::vector<protocol::ClockStatus> clock_statuses() const;
    std::string status_line() const;

    Config config_;
    ConfigReloader reload_;
    EventLoop loop_;
    SignalFd signals_;
    TimerFd wake_timer_;
    TimerFd housekeeping_timer_;
    TimerFd watchdog_timer_;
    std::unique_ptr<engine::Engine> engine_;
    std::unique_ptr<drivers::replay::RecordingWriter> recorder_;
    std::vector<SourceSlot> sources_;
    drivers::replay::ReplaySource* replay_ = nullptr;  // owned by sources_
    std::unique_ptr<ApMapSync> ap_map_;
    hal::MonoTime last_ap_commit_{};
    hal::MonoTime last_apmap_sent_{};
    std::optional<std::uint64_t> apmap_sent_revision_;  // engine WiFi revision last streamed
    ClientServer server_;
    std::map<std::string, protocol::DeviceInfo> devices_;
    std::map<std::string, protocol::PublishedFix> latest_;
    std::map<std::string, std::uint64_t> counters_;
    hal::MonoTime started_{};
    hal::MonoTime last_flush_{};
    std::optional<hal::MonoTime> drain_deadline_;
    bool replay_started_ = false;
    bool paused_ = false;
    bool stop_ = false;
};

}  // namespace seampos::daemon
