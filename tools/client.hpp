// A small client of seamposd's gpsd-style JSON socket, used by the `seampos` tool:
// connect (Unix or TCP), send commands, read one JSON object per line, and turn
// replies into the lines the tool prints.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace seampos::tools {

inline constexpr std::string_view kDefaultSocket = "/run/seampos/seampos.sock";
inline constexpr std::string_view kWatchCommand = R"(?WATCH={"enable":true,"json":true};)";

struct ClientError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The daemon ended the connection in order (end of a replay, shutdown).
struct ConnectionClosed : ClientError {
    using ClientError::ClientError;
};

struct Endpoint {
    std::string socket_path = std::string(kDefaultSocket);
    std::string tcp_host;  // non-empty: connect over TCP instead of the Unix socket
    std::uint16_t tcp_port = 0;
    std::string describe() const;
};

// "HOST:PORT" or "[v6addr]:PORT". Throws ClientError.
Endpoint parse_tcp_endpoint(std::string_view host_port);

// Splits a byte stream into lines (LF, optional CR before it), bounded in length.
class LineSplitter {
public:
    static constexpr std::size_t kMaxLine = 1 << 20;
    void append(std::string_view bytes);
    std::optional<std::string> next_line();  // throws ClientError on an overlong line

private:
    std::string buffer_;
};

class Connection {
public:
    // Throws ClientError naming the endpoint and suggesting the daemon is not running.
    explicit Connection(const Endpoint& endpoint);
    ~Connection();
    Connection(const Connection&) = delete;
    Connection& operator=(const Connection&) = delete;

    void send(std::string_view command);
    // The next JSON object, or empty when `timeout` passes first. Non-JSON lines are
    // skipped. Throws ConnectionClosed when the daemon closes the connection.
    std::optional<nlohmann::json> read_object(std::chrono::milliseconds timeout);
    // Reads until an object of `cls` arrives (others are skipped), or the deadline.
    std::optional<nlohmann::json> wait_for(std::string_view cls, std::chrono::milliseconds timeout);

private:
    int fd_ = -1;
    std::string where_;
    LineSplitter lines_;
};

// One human-readable line for a TPV: time, source, mode, lat, lon, alt, eph, speed.
std::string format_tpv(const nlohmann::json& tpv);
// The report of `seampos status`; `status` may be null (a plain gpsd has no ?STATUS).
std::string format_status(const nlohmann::json& devices, const nlohmann::json& status);

}  // namespace seampos::tools
