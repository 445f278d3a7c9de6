// The daemon's own tables: [daemon], [replay], [record].
#include "daemon/config/table_reader.hpp"

namespace seampos::daemon::config_detail {
namespace {

// TOML has octal integers (0o660); a string "0660" is accepted too.
void read_socket_mode(TableReader& r, std::uint32_t& out) {
    const auto* n = r.take("socket_mode");
    if (n == nullptr) return;
    std::int64_t mode = -1;
    if (n->is_integer()) {
        mode = n->as_integer()->get();
    } else if (n->is_string()) {
        const std::string& s = n->as_string()->get();
        if (!s.empty() && s.find_first_not_of("01234567") == std::string::npos && s.size() <= 4) {
            mode = std::stoll(s, nullptr, 8);
        }
    }
    if (mode < 0 || mode > 0777) r.fail(*n, "socket_mode", "expected an octal mode such as 0o660");
    out = static_cast<std::uint32_t>(mode);
}

}  // namespace

void read_daemon(TableReader r, DaemonSettings& d) {
    r.str("socket", d.socket);
    r.str("socket_group", d.socket_group);
    read_socket_mode(r, d.socket_mode);
    r.str("tcp", d.tcp);
    r.boolean("tcp_allow_remote", d.tcp_allow_remote);
    r.str("log_level", d.log_level);
    if (const auto* n = r.table().get("log_level"); n != nullptr && !is_log_level(d.log_level)) {
        r.fail(*n, "log_level", "expected one of trace, debug, info, warn, error, critical, off");
    }
    r.number("client_stall_timeout_s", d.client_stall_timeout_s, 0.1, 3600.0);
    r.integer("client_queue_max_bytes", d.client_queue_max_bytes, 4096, std::int64_t{1} << 32);
    r.integer("client_high_water_bytes", d.client_high_water_bytes, 1024, std::int64_t{1} << 32);
    r.integer("max_clients", d.max_clients, 1, 4096);
    r.integer("max_bad_requests", d.max_bad_requests, 1, 1000);
    if (r.table().get("ap_map") != nullptr) d.ap_map_given = true;
    r.str("ap_map", d.ap_map);
    r.finish();
}

void read_replay(TableReader r, ReplaySettings& s) {
    r.str("dir", s.dir);
    r.number("rate", s.rate, 0.001, 1000.0);
    r.boolean("fast", s.fast);
    r.boolean("wait_client", s.wait_client);
    r.str("device", s.device);
    r.finish();
}

void read_record(TableReader r, RecordSettings& s) {
    r.str("dir", s.dir);
    r.number("flush_interval_s", s.flush_interval_s, 0.05, 3600.0);
    r.finish();
}

}  // namespace seampos::daemon::config_detail
