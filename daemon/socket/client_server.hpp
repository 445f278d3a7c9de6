// The client side of seamposd: accepts connections on the listeners, frames
// and answers requests, and fans fixes out to watching clients. No client can
// block the daemon: sockets are non-blocking, each output queue is bounded,
// and a client that stops reading is dropped after a timeout.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "daemon/core/event_loop.hpp"
#include "daemon/socket/listener.hpp"
#include "daemon/socket/protocol.hpp"

namespace seampos::daemon {

struct ClientLimits {
    hal::Duration stall_timeout{std::chrono::seconds(5)};
    std::size_t queue_max_bytes = 4u << 20;
    std::size_t high_water_bytes = 256u << 10;
    std::size_t max_clients = 64;
    int max_bad_requests = 3;
};

// What the server asks the daemon for when answering requests.
class ClientHandler {
public:
    virtual ~ClientHandler() = default;
    virtual std::vector<protocol::DeviceInfo> devices() = 0;
    virtual std::string poll_response() = 0;
    virtual std::string status_response() = 0;
    // ?APMAP (seampos): the APMAP line. A handler without an AP map sends an empty one.
    virtual std::string apmap_response();
    virtual void on_watch_enabled() = 0;  // a client has just enabled a watch
};

class ClientServer {
public:
    ClientServer(EventLoop& loop, ClientHandler& handler, ClientLimits limits);
    ~ClientServer();
    ClientServer(const ClientServer&) = delete;
    ClientServer& operator=(const ClientServer&) = delete;

    void add_listener(Listener listener);
    std::vector<std::string> listener_descriptions() const;
    void set_limits(const ClientLimits& limits) { limits_ = limits; }

    // Which watchers a broadcast line is for.
    enum class Audience : std::uint8_t {
        Json,  // every JSON watcher of the device (TPV, CLOCK)
        Pps,   // JSON watchers that also asked "pps":true (TOFF, PPS), as gpsd does
        ApMap, // JSON watchers that asked "apmap":true (APMAP); not per device
    };
    // Queues an encoded line to every client watching `device` that is in the audience.
    void broadcast(const std::string& device, const std::string& line, Audience audience);
    void broadcast_tpv(const std::string& device, const std::string& line) {
        broadcast(device, line, Audience::Json);
    }
    // Drops clients that made no write progress within the stall timeout.
    void check_stalls(hal::MonoTime now);

    // Backpressure for --fast replays: some watching client has a long queue.
    bool any_above_high_water() const;
    // Every byte queued to every client has been handed to the kernel.
    bool all_flushed() const;
    // End of service: half-close each client once its queue is empty, then
    // wait for the client to close (so nothing sent is lost to a reset).
    void begin_drain();
    std::size_t client_count() const { return clients_.size(); }
    std::size_t watching_count() const;
    // Some client would receive a broadcast to this audience (any device).
    bool any_in_audience(Audience audience) const;

    // Closes every client and listener and removes the Unix socket files.
    void close_all();
    protocol::ClientCounters counters() const;

private:
    struct Client;

    void on_accept(int listen_fd);
    void on_client_event(int fd, std::uint32_t events);
    void read_client(Client& c, hal::MonoTime now);
    void handle_request(Client& c, const std::string& text);
    void answer_watch(Client& c, const protocol::WatchParams& params);
    void reject(Client& c, const std::string& message);
    void enqueue(Client& c, const std::string& line, hal::MonoTime now);
    void flush(Client& c, hal::MonoTime now);
    void update_interest(Client& c);
    void drop(int fd);
    void drop_marked();

    EventLoop& loop_;
    ClientHandler& handler_;
    ClientLimits limits_;
    std::vector<Listener> listeners_;
    std::unordered_map<int, std::unique_ptr<Client>> clients_;
    std::vector<int> to_drop_;
    bool draining_ = false;
    protocol::ClientCounters counters_;
};

}  // namespace seampos::daemon
