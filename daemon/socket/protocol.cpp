// Request framing and parsing. Pure functions of their input: the fuzzer feeds
// them arbitrary bytes, so every path returns a value and nothing throws.
#include "daemon/socket/protocol.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <cctype>

namespace seampos::daemon::protocol {
namespace {

using nlohmann::json;

std::string_view trim(std::string_view s) {
    auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
    while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
    return s;
}

// Quotes a client's text for an error message without letting control bytes through.
std::string printable(std::string_view s) {
    constexpr std::size_t kMax = 40;
    std::string out;
    for (char c : s.substr(0, kMax)) {
        const auto u = static_cast<unsigned char>(c);
        out += (u >= 0x20 && u < 0x7f) ? c : '?';
    }
    if (s.size() > kMax) out += "...";
    return out;
}

struct CommandName {
    std::string_view name;
    Command command;
};
constexpr std::array<CommandName, 6> kCommands{{
    {"WATCH", Command::Watch},
    {"POLL", Command::Poll},
    {"DEVICES", Command::Devices},
    {"VERSION", Command::Version},
    {"STATUS", Command::Status},
    {"APMAP", Command::ApMap},
}};

// Reads one optional attribute of a given JSON type; a wrong type is an error.
template <class T>
bool read_attr(const json& obj, const char* key, std::optional<T>& out, std::string& error) {
    const auto it = obj.find(key);
    if (it == obj.end()) return true;
    bool ok = false;
    if constexpr (std::is_same_v<T, bool>) {
        ok = it->is_boolean();
    } else if constexpr (std::is_same_v<T, int>) {
        // gpsd accepts raw as an integer; older clients send booleans.
        if (it->is_boolean()) {
            out = it->template get<bool>() ? 1 : 0;
            return true;
        }
        ok = it->is_number_integer() && it->template get<std::int64_t>() >= 0 &&
             it->template get<std::int64_t>() <= 2;
    } else {
        ok = it->is_string();
    }
    if (!ok) {
        error = std::string("Invalid WATCH: bad value for '") + key + "'";
        return false;
    }
    out = it->template get<T>();
    return true;
}

ParseResult parse_watch(std::string_view args) {
    Request req{Command::Watch, {}};
    if (args.empty()) return req;  // bare ?WATCH; reports the current state
    const json obj = json::parse(args.begin(), args.end(), nullptr, /*allow_exceptions=*/false);
    if (obj.is_discarded() || !obj.is_object()) {
        return RequestError{"Invalid WATCH: not a JSON object"};
    }
    // gpsd's own keys; unknown keys are ignored so newer clients keep working.
    WatchParams& p = req.watch;
    std::string error;
    const bool ok = read_attr(obj, "enable", p.enable, error) &&
                    read_attr(obj, "json", p.json, error) &&
                    read_attr(obj, "nmea", p.nmea, error) && read_attr(obj, "raw", p.raw, error) &&
                    read_attr(obj, "scaled", p.scaled, error) &&
                    read_attr(obj, "timing", p.timing, error) &&
                    read_attr(obj, "split24", p.split24, error) &&
                    read_attr(obj, "pps", p.pps, error) &&
                    read_attr(obj, "apmap", p.apmap, error) &&
                    read_attr(obj, "device", p.device, error);
    if (!ok) return RequestError{error};
    return req;
}

}  // namespace

ParseResult parse_request(std::string_view text) {
    text = trim(text);
    if (!text.empty() && text.back() == ';') text = trim(text.substr(0, text.size() - 1));
    if (text.empty() || text.front() != '?') {
        return RequestError{"Missing '?' at start of request '" + printable(text) + "'"};
    }
    const std::string_view body = text.substr(1);
    const std::size_t eq = body.find('=');
    const std::string_view name = trim(body.substr(0, eq));
    const std::string_view args = eq == std::string_view::npos ? std::string_view{}
                                                               : trim(body.substr(eq + 1));
    for (const auto& c : kCommands) {
        if (c.name != name) continue;
        if (c.command == Command::Watch) return parse_watch(args);
        if (!args.empty()) {
            return RequestError{"Request '" + std::string(name) + "' takes no arguments"};
        }
        return Request{c.command, {}};
    }
    return RequestError{"Unrecognized request '" + printable(name) + "'"};
}

std::vector<std::string> RequestFramer::push(std::string_view bytes) {
    std::vector<std::string> out;
    for (char c : bytes) {
        if (overflowed_) break;
        const bool terminator = c == '\n' || c == '\r' || (c == ';' && !in_string_);
        if (terminator) {
            if (c == ';') current_ += c;
            finish(out);
            continue;
        }
        if (current_.size() >= max_bytes_) {
            overflowed_ = true;
            current_.clear();
            break;
        }
        current_ += c;
        // Track JSON strings so a ';' inside a device path does not split a request.
        if (escaped_) {
            escaped_ = false;
        } else if (in_string_ && c == '\\') {
            escaped_ = true;
        } else if (c == '"') {
            in_string_ = !in_string_;
        }
    }
    return out;
}

void RequestFramer::finish(std::vector<std::string>& out) {
    if (!trim(current_).empty() && trim(current_) != ";") out.push_back(std::move(current_));
    current_.clear();
    in_string_ = false;
    escaped_ = false;
}

void apply_watch(WatchState& state, const WatchParams& params) {
    if (params.enable) state.enable = *params.enable;
    if (params.json) state.json = *params.json;
    if (params.nmea) state.nmea = *params.nmea;
    if (params.raw) state.raw = *params.raw;
    if (params.scaled) state.scaled = *params.scaled;
    if (params.timing) state.timing = *params.timing;
    if (params.split24) state.split24 = *params.split24;
    if (params.pps) state.pps = *params.pps;
    if (params.apmap) state.apmap = *params.apmap;
    if (params.device) state.device = *params.device;
    // gpsd: enabling a watch without naming a format means JSON.
    if (params.enable && *params.enable && !params.json && !state.nmea && state.raw == 0) {
        state.json = true;
    }
}

}  // namespace seampos::daemon::protocol
