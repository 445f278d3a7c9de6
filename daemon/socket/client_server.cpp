// Client connections: framing, request dispatch and bounded, non-blocking output.
#include "daemon/socket/client_server.hpp"

#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace seampos::daemon {

struct ClientServer::Client {
    UniqueFd fd;
    std::string peer;
    protocol::RequestFramer framer;
    protocol::WatchState watch;
    std::deque<std::string> queue;
    std::size_t queued_bytes = 0;  // including the part of front() already sent
    std::size_t front_sent = 0;
    hal::MonoTime last_progress{};
    int bad_streak = 0;
    bool close_when_flushed = false;  // after a fatal ERROR, or the peer's EOF
    bool half_closed = false;         // our side shut down while draining
    bool dropped = false;
    std::uint32_t interest = 0;
};

std::string ClientHandler::apmap_response() { return "{\"class\":\"APMAP\",\"aps\":[]}\r\n"; }

namespace {

bool in_audience(const protocol::WatchState& w, ClientServer::Audience audience) {
    if (!w.enable || !w.json) return false;
    switch (audience) {
        case ClientServer::Audience::Json: return true;
        case ClientServer::Audience::Pps: return w.pps;
        case ClientServer::Audience::ApMap: return w.apmap;
    }
    return false;
}

}  // namespace

ClientServer::ClientServer(EventLoop& loop, ClientHandler& handler, ClientLimits limits)
    : loop_(loop), handler_(handler), limits_(limits) {}

ClientServer::~ClientServer() { close_all(); }

void ClientServer::add_listener(Listener listener) {
    const int fd = listener.fd.get();
    spdlog::info("listening on {}", listener.description);
    listeners_.push_back(std::move(listener));
    loop_.watch(fd, EPOLLIN, [this, fd](std::uint32_t) { on_accept(fd); });
}

std::vector<std::string> ClientServer::listener_descriptions() const {
    std::vector<std::string> out;
    for (const auto& l : listeners_) out.push_back(l.description);
    return out;
}

void ClientServer::on_accept(int listen_fd) {
    // Accept everything pending; the listener is level-triggered, so a burst
    // larger than this loop is picked up on the next wake.
    for (int i = 0; i < 16; ++i) {
        UniqueFd fd(accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
        if (!fd) {
            if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
                spdlog::warn("accept: {}", std::strerror(errno));
            }
            return;
        }
        if (clients_.size() >= limits_.max_clients) {
            spdlog::warn("refusing a client: {} connected already", clients_.size());
            continue;  // fd closes here
        }
        auto c = std::make_unique<Client>();
        c->framer = protocol::RequestFramer(protocol::kMaxRequestBytes);
        const int raw = fd.get();
        c->fd = std::move(fd);
        c->peer = "client fd " + std::to_string(raw);
        ++counters_.accepted;
        Client& ref = *c;
        clients_.emplace(raw, std::move(c));
        loop_.watch(raw, EPOLLIN, [this, raw](std::uint32_t ev) { on_client_event(raw, ev); });
        ref.interest = EPOLLIN;
        spdlog::debug("{} connected", ref.peer);
        enqueue(ref, protocol::encode_version(), monotonic_now());
    }
}

void ClientServer::on_client_event(int fd, std::uint32_t events) {
    const auto it = clients_.find(fd);
    if (it == clients_.end()) return;
    Client& c = *it->second;
    const hal::MonoTime now = monotonic_now();
    if ((events & EPOLLOUT) != 0U) flush(c, now);
    if ((events & (EPOLLIN | EPOLLHUP | EPOLLERR)) != 0U && !c.dropped) read_client(c, now);
    if (!c.dropped) update_interest(c);
    drop_marked();
}

void ClientServer::read_client(Client& c, hal::MonoTime now) {
    char buf[4096];
    // Bounded per wake so one chatty client cannot starve the others.
    for (int i = 0; i < 16 && !c.dropped; ++i) {
        const ssize_t n = ::recv(c.fd.get(), buf, sizeof buf, 0);
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
            spdlog::debug("{}: recv: {}", c.peer, std::strerror(errno));
            c.dropped = true;
            to_drop_.push_back(c.fd.get());
            return;
        }
        if (n == 0) {
            // The peer will send nothing more; finish sending what it asked for.
            c.close_when_flushed = true;
            c.interest &= ~static_cast<std::uint32_t>(EPOLLIN);
            if (c.queued_bytes == 0 || c.half_closed) {
                c.dropped = true;
                to_drop_.push_back(c.fd.get());
            }
            return;
        }
        if (c.close_when_flushed) continue;  // discard input after a fatal error
        for (const std::string& req : c.framer.push({buf, static_cast<std::size_t>(n)})) {
            handle_request(c, req);
            if (c.close_when_flushed) break;
        }
        if (c.framer.overflowed() && !c.close_when_flushed) {
            ++counters_.bad_requests;
            ++counters_.dropped_garbage;
            enqueue(c, protocol::encode_error("request longer than " +
                                              std::to_string(protocol::kMaxRequestBytes) +
                                              " bytes; closing"),
                    now);
            c.close_when_flushed = true;
        }
    }
}

void ClientServer::handle_request(Client& c, const std::string& text) {
    const protocol::ParseResult parsed = protocol::parse_request(text);
    if (const auto* err = std::get_if<protocol::RequestError>(&parsed)) {
        reject(c, err->message);
        return;
    }
    c.bad_streak = 0;
    const auto& req = std::get<protocol::Request>(parsed);
    const hal::MonoTime now = monotonic_now();
    switch (req.command) {
        case protocol::Command::Watch: answer_watch(c, req.watch); break;
        case protocol::Command::Poll: enqueue(c, handler_.poll_response(), now); break;
        case protocol::Command::Devices:
            enqueue(c, protocol::encode_devices(handler_.devices()), now);
            break;
        case protocol::Command::Version: enqueue(c, protocol::encode_version(), now); break;
        case protocol::Command::Status: enqueue(c, handler_.status_response(), now); break;
        case protocol::Command::ApMap: enqueue(c, handler_.apmap_response(), now); break;
    }
}

void ClientServer::answer_watch(Client& c, const protocol::WatchParams& params) {
    const hal::MonoTime now = monotonic_now();
    const bool was_enabled = c.watch.enable;
    protocol::apply_watch(c.watch, params);
    // gpsd answers an enabling WATCH with DEVICES first, then the WATCH state.
    if (c.watch.enable) enqueue(c, protocol::encode_devices(handler_.devices()), now);
    enqueue(c, protocol::encode_watch(c.watch), now);
    if (c.watch.enable && !was_enabled) handler_.on_watch_enabled();
}

void ClientServer::reject(Client& c, const std::string& message) {
    ++counters_.bad_requests;
    ++c.bad_streak;
    enqueue(c, protocol::encode_error(message), monotonic_now());
    if (c.bad_streak >= limits_.max_bad_requests) {
        ++counters_.dropped_garbage;
        spdlog::info("{}: {} bad requests in a row; closing", c.peer, c.bad_streak);
        c.close_when_flushed = true;
    }
}

void ClientServer::enqueue(Client& c, const std::string& line, hal::MonoTime now) {
    if (c.dropped || c.half_closed) return;
    if (c.queued_bytes + line.size() > limits_.queue_max_bytes) {
        ++counters_.dropped_stalled;
        spdlog::warn("{}: output queue over {} bytes; dropping the client", c.peer,
                     limits_.queue_max_bytes);
        c.dropped = true;
        to_drop_.push_back(c.fd.get());
        return;
    }
    if (c.queued_bytes == 0) c.last_progress = now;  // the stall clock starts now
    c.queue.push_back(line);
    c.queued_bytes += line.size();
    flush(c, now);
}

void ClientServer::flush(Client& c, hal::MonoTime now) {
    while (!c.queue.empty() && !c.dropped) {
        const std::string& front = c.queue.front();
        const ssize_t n = ::send(c.fd.get(), front.data() + c.front_sent,
                                 front.size() - c.front_sent, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
            spdlog::debug("{}: send: {}", c.peer, std::strerror(errno));
            c.dropped = true;
            to_drop_.push_back(c.fd.get());
            return;
        }
        c.last_progress = now;
        c.front_sent += static_cast<std::size_t>(n);
        c.queued_bytes -= static_cast<std::size_t>(n);
        if (c.front_sent == front.size()) {
            c.queue.pop_front();
            c.front_sent = 0;
        }
    }
    if (!c.queue.empty() || c.dropped) return;
    if (c.close_when_flushed) {
        c.dropped = true;
        to_drop_.push_back(c.fd.get());
    } else if (draining_ && !c.half_closed) {
        ::shutdown(c.fd.get(), SHUT_WR);
        c.half_closed = true;
    }
}

void ClientServer::update_interest(Client& c) {
    std::uint32_t want = c.close_when_flushed && !draining_ ? 0U : static_cast<std::uint32_t>(EPOLLIN);
    if (draining_) want = EPOLLIN;  // wait for the peer's EOF
    if (!c.queue.empty()) want |= EPOLLOUT;
    if (want != c.interest) {
        loop_.modify(c.fd.get(), want);
        c.interest = want;
    }
}

void ClientServer::broadcast(const std::string& device, const std::string& line, Audience audience) {
    const hal::MonoTime now = monotonic_now();
    for (auto& [fd, c] : clients_) {
        if (!in_audience(c->watch, audience) || c->close_when_flushed) continue;
        // The AP map belongs to no one device, so a device filter does not hide it.
        if (audience != Audience::ApMap && c->watch.device && *c->watch.device != device) continue;
        enqueue(*c, line, now);
        if (!c->dropped) update_interest(*c);
    }
    drop_marked();
}

void ClientServer::check_stalls(hal::MonoTime now) {
    for (auto& [fd, c] : clients_) {
        if (c->dropped || c->queued_bytes == 0) continue;
        if (now - c->last_progress > limits_.stall_timeout) {
            ++counters_.dropped_stalled;
            spdlog::warn("{}: no progress for {} ms with {} bytes queued; dropping the client",
                         c->peer,
                         std::chrono::duration_cast<std::chrono::milliseconds>(now - c->last_progress).count(),
                         c->queued_bytes);
            c->dropped = true;
            to_drop_.push_back(fd);
        }
    }
    drop_marked();
}

bool ClientServer::any_above_high_water() const {
    return std::any_of(clients_.begin(), clients_.end(), [this](const auto& kv) {
        return kv.second->watch.enable && kv.second->queued_bytes > limits_.high_water_bytes;
    });
}

bool ClientServer::all_flushed() const {
    return std::all_of(clients_.begin(), clients_.end(),
                       [](const auto& kv) { return kv.second->queued_bytes == 0; });
}

bool ClientServer::any_in_audience(Audience audience) const {
    return std::any_of(clients_.begin(), clients_.end(), [audience](const auto& kv) {
        return !kv.second->close_when_flushed && in_audience(kv.second->watch, audience);
    });
}

std::size_t ClientServer::watching_count() const {
    return static_cast<std::size_t>(std::count_if(
        clients_.begin(), clients_.end(), [](const auto& kv) { return kv.second->watch.enable; }));
}

void ClientServer::begin_drain() {
    draining_ = true;
    for (auto& l : listeners_) loop_.unwatch(l.fd.get());  // no new clients from here on
    const hal::MonoTime now = monotonic_now();
    for (auto& [fd, c] : clients_) {
        flush(*c, now);
        if (!c->dropped) update_interest(*c);
    }
    drop_marked();
}

void ClientServer::drop(int fd) {
    const auto it = clients_.find(fd);
    if (it == clients_.end()) return;
    spdlog::debug("{} closed", it->second->peer);
    loop_.unwatch(fd);
    clients_.erase(it);  // closes the fd
}

void ClientServer::drop_marked() {
    std::vector<int> fds;
    fds.swap(to_drop_);
    for (int fd : fds) drop(fd);
}

void ClientServer::close_all() {
    while (!clients_.empty()) drop(clients_.begin()->first);
    for (auto& l : listeners_) {
        loop_.unwatch(l.fd.get());
        l.fd.reset();
        if (!l.unix_path.empty()) ::unlink(l.unix_path.c_str());
    }
    listeners_.clear();
}

protocol::ClientCounters ClientServer::counters() const {
    protocol::ClientCounters c = counters_;
    c.connected = clients_.size();
    return c;
}

}  // namespace seampos::daemon
