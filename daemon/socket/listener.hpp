// Listening sockets: the Unix stream socket clients use and the optional
// loopback TCP port that libgps and gpsd's Python client need.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "daemon/core/event_loop.hpp"

namespace seampos::daemon {

struct ListenError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Listener {
    UniqueFd fd;
    std::string description;  // "unix:/run/seampos/seampos.sock" or "tcp:127.0.0.1:2947"
    std::string unix_path;    // removed again at shutdown; empty for TCP
};

// Binds a Unix stream socket at `path`: creates the parent folder, replaces a
// stale socket file, refuses when a live daemon answers on it, then applies
// `mode` and (when not empty) chgrp to `group`. Throws ListenError.
Listener listen_unix(const std::string& path, std::uint32_t mode, const std::string& group);

// Binds "ADDR:PORT" ("127.0.0.1:2947", "localhost:0", "[::1]:2947"). A
// non-loopback address is refused unless allow_remote. Port 0 picks a free
// port; the description names the one bound. Throws ListenError.
Listener listen_tcp(const std::string& addr_port, bool allow_remote);

}  // namespace seampos::daemon
