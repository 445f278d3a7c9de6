// Socket setup for the client listeners.
#include "daemon/socket/listener.hpp"

#include <arpa/inet.h>
#include <grp.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <system_error>

namespace seampos::daemon {
namespace {

std::string errno_text() { return std::strerror(errno); }

sockaddr_un unix_address(const std::string& path) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof addr.sun_path) {
        throw ListenError("socket path too long (max " + std::to_string(sizeof addr.sun_path - 1) +
                          " bytes): " + path);
    }
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    return addr;
}

// An existing socket file either belongs to a live daemon (connect succeeds)
// or is left over from one that died (ECONNREFUSED): only the latter may go.
void remove_stale_socket(const std::string& path, const sockaddr_un& addr) {
    struct stat st {};
    if (lstat(path.c_str(), &st) != 0) return;
    if (!S_ISSOCK(st.st_mode)) throw ListenError(path + " exists and is not a socket");
    UniqueFd probe(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!probe) throw ListenError("socket(AF_UNIX): " + errno_text());
    if (connect(probe.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) {
        throw ListenError("another seamposd is already listening on " + path);
    }
    if (errno != ECONNREFUSED && errno != ENOENT) {
        throw ListenError("cannot probe " + path + ": " + errno_text());
    }
    if (unlink(path.c_str()) != 0 && errno != ENOENT) {
        throw ListenError("cannot remove stale socket " + path + ": " + errno_text());
    }
}

void apply_permissions(const std::string& path, std::uint32_t mode, const std::string& group) {
    if (!group.empty()) {
        const struct group* g = getgrnam(group.c_str());
        if (g == nullptr) throw ListenError("socket_group '" + group + "' does not exist");
        if (chown(path.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0) {
            throw ListenError("chgrp " + group + " " + path + ": " + errno_text());
        }
    }
    if (chmod(path.c_str(), static_cast<mode_t>(mode)) != 0) {
        throw ListenError("chmod " + path + ": " + errno_text());
    }
}

struct HostPort {
    std::string host;
    std::string port;
};

HostPort split_host_port(const std::string& s) {
    std::size_t colon = s.rfind(':');
    if (colon == std::string::npos || colon + 1 == s.size()) {
        throw ListenError("tcp address '" + s + "' is not ADDR:PORT");
    }
    std::string host = s.substr(0, colon);
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
        host = host.substr(1, host.size() - 2);
    }
    const std::string port = s.substr(colon + 1);
    if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 ||
        std::stoi(port) > 65535) {
        throw ListenError("tcp port '" + port + "' is not a number 0..65535");
    }
    return {host.empty() ? "127.0.0.1" : host, port};
}

bool is_loopback(const sockaddr* sa) {
    if (sa->sa_family == AF_INET) {
        const auto* in = reinterpret_cast<const sockaddr_in*>(sa);
        return (ntohl(in->sin_addr.s_addr) >> 24) == 127;
    }
    if (sa->sa_family == AF_INET6) {
        const auto* in6 = reinterpret_cast<const sockaddr_in6*>(sa);
        return IN6_IS_ADDR_LOOPBACK(&in6->sin6_addr);
    }
    return false;
}

std::string describe(const sockaddr_storage& ss) {
    char host[INET6_ADDRSTRLEN] = {};
    int port = 0;
    if (ss.ss_family == AF_INET) {
        const auto* in = reinterpret_cast<const sockaddr_in*>(&ss);
        inet_ntop(AF_INET, &in->sin_addr, host, sizeof host);
        port = ntohs(in->sin_port);
        return "tcp:" + std::string(host) + ":" + std::to_string(port);
    }
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(&ss);
    inet_ntop(AF_INET6, &in6->sin6_addr, host, sizeof host);
    port = ntohs(in6->sin6_port);
    return "tcp:[" + std::string(host) + "]:" + std::to_string(port);
}

}  // namespace

Listener listen_unix(const std::string& path, std::uint32_t mode, const std::string& group) {
    const sockaddr_un addr = unix_address(path);
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    if (ec) throw ListenError("cannot create " + parent.string() + ": " + ec.message());
    remove_stale_socket(path, addr);
    UniqueFd fd(socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!fd) throw ListenError("socket(AF_UNIX): " + errno_text());
    if (bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        throw ListenError("bind " + path + ": " + errno_text());
    }
    try {
        apply_permissions(path, mode, group);
    } catch (...) {
        unlink(path.c_str());
        throw;
    }
    if (listen(fd.get(), 16) != 0) {
        unlink(path.c_str());
        throw ListenError("listen " + path + ": " + errno_text());
    }
    return Listener{std::move(fd), "unix:" + path, path};
}

Listener listen_tcp(const std::string& addr_port, bool allow_remote) {
    const HostPort hp = split_host_port(addr_port);
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE;
    addrinfo* res = nullptr;
    if (const int rc = getaddrinfo(hp.host.c_str(), hp.port.c_str(), &hints, &res); rc != 0) {
        throw ListenError("tcp address '" + addr_port + "': " + gai_strerror(rc));
    }
    std::unique_ptr<addrinfo, void (*)(addrinfo*)> guard(res, freeaddrinfo);
    if (!allow_remote && !is_loopback(res->ai_addr)) {
        throw ListenError("tcp address '" + addr_port +
                          "' is not loopback; set daemon.tcp_allow_remote = true to allow it");
    }
    UniqueFd fd(socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!fd) throw ListenError("socket: " + errno_text());
    const int one = 1;
    setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(fd.get(), res->ai_addr, res->ai_addrlen) != 0) {
        throw ListenError("bind tcp " + addr_port + ": " + errno_text());
    }
    if (listen(fd.get(), 16) != 0) throw ListenError("listen tcp " + addr_port + ": " + errno_text());
    sockaddr_storage bound{};
    socklen_t len = sizeof bound;
    getsockname(fd.get(), reinterpret_cast<sockaddr*>(&bound), &len);
    return Listener{std::move(fd), describe(bound), ""};
}

}  // namespace seampos::daemon
