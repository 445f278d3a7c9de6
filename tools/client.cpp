#include "tools/client.hpp"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>

namespace seampos::tools {

using nlohmann::json;

std::string Endpoint::describe() const {
    if (!tcp_host.empty()) return "tcp " + tcp_host + ":" + std::to_string(tcp_port);
    return socket_path;
}

Endpoint parse_tcp_endpoint(std::string_view host_port) {
    const auto colon = host_port.rfind(':');
    if (colon == std::string_view::npos || colon == 0) {
        throw ClientError("--tcp wants HOST:PORT, got \"" + std::string(host_port) + "\"");
    }
    std::string_view host = host_port.substr(0, colon);
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
    const std::string_view port = host_port.substr(colon + 1);
    unsigned value = 0;
    auto r = std::from_chars(port.data(), port.data() + port.size(), value);
    if (r.ec != std::errc{} || r.ptr != port.data() + port.size() || value == 0 || value > 65535) {
        throw ClientError("--tcp: bad port \"" + std::string(port) + "\"");
    }
    Endpoint e;
    e.tcp_host = std::string(host);
    e.tcp_port = static_cast<std::uint16_t>(value);
    return e;
}

void LineSplitter::append(std::string_view bytes) { buffer_.append(bytes); }

std::optional<std::string> LineSplitter::next_line() {
    const auto lf = buffer_.find('\n');
    if (lf == std::string::npos) {
        if (buffer_.size() > kMaxLine) throw ClientError("reply line longer than 1 MiB");
        return std::nullopt;
    }
    std::string line = buffer_.substr(0, lf);
    buffer_.erase(0, lf + 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
}

namespace {

int connect_unix(const std::string& path, std::string& error) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof addr.sun_path) {
        error = "socket path too long";
        return -1;
    }
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        error = std::strerror(errno);
        return -1;
    }
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        error = std::strerror(errno);
        ::close(fd);
        return -1;
    }
    return fd;
}

int connect_tcp(const std::string& host, std::uint16_t port, std::string& error) {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo* found = nullptr;
    const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
    if (rc != 0) {
        error = ::gai_strerror(rc);
        return -1;
    }
    int fd = -1;
    error = "no address";
    for (addrinfo* a = found; a != nullptr && fd < 0; a = a->ai_next) {
        fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
        if (fd >= 0 && ::connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
            error = std::strerror(errno);
            ::close(fd);
            fd = -1;
        }
    }
    ::freeaddrinfo(found);
    return fd;
}

}  // namespace

Connection::Connection(const Endpoint& endpoint) : where_(endpoint.describe()) {
    std::string error;
    fd_ = endpoint.tcp_host.empty() ? connect_unix(endpoint.socket_path, error)
                                    : connect_tcp(endpoint.tcp_host, endpoint.tcp_port, error);
    if (fd_ < 0) {
        throw ClientError("cannot connect to seamposd at " + where_ + ": " + error +
                          " (is seamposd running? see --socket / --tcp)");
    }
}

Connection::~Connection() {
    if (fd_ >= 0) ::close(fd_);
}

void Connection::send(std::string_view command) {
    std::size_t done = 0;
    while (done < command.size()) {
        const ssize_t n = ::send(fd_, command.data() + done, command.size() - done, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) throw ClientError("sending to " + where_ + ": " + std::strerror(errno));
        done += static_cast<std::size_t>(n);
    }
}

std::optional<json> Connection::read_object(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
        while (auto line = lines_.next_line()) {
            json j = json::parse(*line, nullptr, false);
            if (!j.is_discarded() && j.is_object()) return j;
        }
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return std::nullopt;
        pollfd p{fd_, POLLIN, 0};
        const int rc = ::poll(&p, 1, static_cast<int>(left.count()));
        if (rc < 0 && errno == EINTR) continue;
        if (rc < 0) throw ClientError(std::string("poll: ") + std::strerror(errno));
        if (rc == 0) return std::nullopt;
        char buf[8192];
        const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw ClientError("reading from " + where_ + ": " + std::strerror(errno));
        if (n == 0) throw ConnectionClosed("seamposd at " + where_ + " closed the connection");
        lines_.append(std::string_view(buf, static_cast<std::size_t>(n)));
    }
}

std::optional<json> Connection::wait_for(std::string_view cls, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return std::nullopt;
        auto j = read_object(left);
        if (!j) return std::nullopt;
        if (j->value("class", "") == cls) return j;
    }
}

// --- printing -----------------------------------------------------------------

namespace {

std::string num(const json& j, const char* key, int decimals, const char* unit = "") {
    auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return "-";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f%s", decimals, it->get<double>(), unit);
    return buf;
}

std::string mode_name(const json& tpv) {
    switch (tpv.value("mode", 0)) {
        case 1: return "nofix";
        case 2: return "2D";
        case 3: return "3D";
        default: return "?";
    }
}

std::string counters_line(const json& counters) {
    std::string out;
    if (!counters.is_object()) return out;
    for (const auto& [key, value] : counters.items()) {
        out += (out.empty() ? "" : "  ") + key + " " + value.dump();
    }
    return out;
}

}  // namespace

std::string format_tpv(const json& tpv) {
    char buf[320];
    std::snprintf(buf, sizeof buf, "%-24s %-6s %-5s lat %s lon %s alt %s eph %s speed %s",
                  tpv.value("time", std::string("-")).c_str(),
                  tpv.value("source", std::string("-")).c_str(), mode_name(tpv).c_str(),
                  num(tpv, "lat", 7).c_str(), num(tpv, "lon", 7).c_str(),
                  num(tpv, "alt", 1, " m").c_str(), num(tpv, "eph", 1, " m").c_str(),
                  num(tpv, "speed", 2, " m/s").c_str());
    return buf;
}

std::string format_status(const json& devices, const json& status) {
    std::string out = "devices:\n";
    const json list = devices.is_object() ? devices.value("devices", json::array()) : json::array();
    if (list.empty()) out += "  (none)\n";
    for (const auto& d : list) {
        out += "  " + d.value("path", std::string("?")) + "  driver " + d.value("driver", std::string("?"));
        if (d.contains("activated")) out += "  activated " + d.value("activated", std::string());
        out += "\n";
    }
    if (!status.is_object()) return out + "status: not available (the daemon has no ?STATUS)\n";
    out += "sources:\n";
    for (const auto& s : status.value("sources", json::array())) {
        out += "  " + s.value("name", std::string("?")) +
               (s.value("fd_open", false) ? "  open" : "  closed") +
               (s.value("finished", false) ? "  finished" : "") + "\n";
        const std::string c = counters_line(s.value("counters", json::object()));
        if (!c.empty()) out += "    " + c + "\n";
    }
    out += "engine: " + counters_line(status.value("engine", json::object())) + "\n";
    out += "clients: " + counters_line(status.value("clients", json::object())) + "\n";
    out += "uptime " + num(status, "uptime_s", 1, " s") + ", release " +
           status.value("release", std::string("?")) + "\n";
    return out;
}

}  // namespace seampos::tools
