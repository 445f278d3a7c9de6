#include "drivers/replay/recording.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace seampos::drivers::replay {

namespace fs = std::filesystem;
using nlohmann::json;

bool DeviceEntry::has_stream(std::string_view stream) const {
    for (const auto& s : streams) {
        if (s == stream) return true;
    }
    return false;
}

const DeviceEntry* Manifest::find_device(std::string_view id) const {
    for (const auto& d : devices) {
        if (d.id == id) return &d;
    }
    return nullptr;
}

DeviceEntry* Manifest::find_device(std::string_view id) {
    for (auto& d : devices) {
        if (d.id == id) return &d;
    }
    return nullptr;
}

std::optional<std::chrono::year_month_day> parse_iso_date(std::string_view text) {
    if (text.size() != 10 || text[4] != '-' || text[7] != '-') return std::nullopt;
    int y = 0;
    unsigned m = 0;
    unsigned d = 0;
    auto num = [&](std::size_t pos, std::size_t len, auto& out) {
        const char* end = text.data() + pos + len;
        auto r = std::from_chars(text.data() + pos, end, out);
        return r.ec == std::errc{} && r.ptr == end;
    };
    if (!num(0, 4, y) || !num(5, 2, m) || !num(8, 2, d)) return std::nullopt;
    std::chrono::year_month_day ymd{std::chrono::year{y}, std::chrono::month{m},
                                    std::chrono::day{d}};
    if (!ymd.ok()) return std::nullopt;
    return ymd;
}

std::string format_iso_date(std::chrono::year_month_day date) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%04d-%02u-%02u", static_cast<int>(date.year()),
                  static_cast<unsigned>(date.month()), static_cast<unsigned>(date.day()));
    return buf;
}

// --- manifest -----------------------------------------------------------------

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) {
    throw RecordingError(where + ": " + what);
}

std::optional<std::string> optional_string(const json& obj, const char* key,
                                           const std::string& where) {
    auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) return std::nullopt;
    if (!it->is_string()) fail(where, std::string("\"") + key + "\" must be a string or null");
    return it->get<std::string>();
}

// Either case, as any tool may have written it; an empty string (older
// simulator output for a device without one) is no address.
template <class Address>
std::optional<Address> optional_address(const json& obj, const char* key, const std::string& where) {
    const auto text = optional_string(obj, key, where);
    if (!text || text->empty()) return std::nullopt;
    const auto address = Address::parse(*text);
    if (!address) fail(where, std::string("\"") + key + "\" must be an address such as \"02:5e:a0:00:00:01\", or null");
    return address;
}

double required_number(const json& obj, const char* key, const std::string& where) {
    auto it = obj.find(key);
    if (it == obj.end() || !it->is_number()) {
        fail(where, std::string("\"") + key + "\" must be a number");
    }
    return it->get<double>();
}

}  // namespace

// Device ids name folders, so they must not escape the recording folder.
bool is_valid_device_id(std::string_view id) {
    if (id.empty() || id == "." || id == "..") return false;
    for (char c : id) {
        const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                        (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
        if (!ok) return false;
    }
    return true;
}

namespace {

DeviceEntry parse_device(const json& j, std::size_t index, const std::string& where) {
    const std::string at = where + ": devices[" + std::to_string(index) + "]";
    if (!j.is_object()) fail(at, "must be an object");
    DeviceEntry d;
    auto id = optional_string(j, "id", at);
    if (!id || !is_valid_device_id(*id)) {
        fail(at, "\"id\" is required: a non-empty name of letters, digits, '_', '-', '.'");
    }
    d.id = *id;
    d.bd_addr = optional_address<hal::BdAddr>(j, "bd_addr", at);
    d.wifi_mac = optional_address<hal::MacAddress>(j, "wifi_mac", at);
    if (auto it = j.find("streams"); it != j.end()) {
        if (!it->is_array()) fail(at, "\"streams\" must be an array of file names");
        for (const auto& s : *it) {
            if (!s.is_string()) fail(at, "\"streams\" must be an array of file names");
            d.streams.push_back(s.get<std::string>());
        }
    }
    if (auto it = j.find("nmea"); it != j.end() && !it->is_null()) {
        if (!it->is_object()) fail(at, "\"nmea\" must be an object");
        if (auto date = optional_string(*it, "initial_date", at + ".nmea")) {
            d.nmea_initial_date = parse_iso_date(*date);
            if (!d.nmea_initial_date) fail(at, "nmea.initial_date \"" + *date + "\" is not YYYY-MM-DD");
        }
    }
    return d;
}

void parse_header(const json& j, const std::string& where, Manifest& m) {
    auto format = optional_string(j, "format", where);
    if (!format || *format != kFormatName) {
        fail(where, "not a seampos recording manifest (\"format\" is " +
                        (format ? "\"" + *format + "\"" : std::string("missing")) +
                        ", expected \"" + std::string(kFormatName) + "\")");
    }
    auto it = j.find("version");
    if (it == j.end() || !it->is_number_integer()) fail(where, "\"version\" must be an integer");
    m.version = it->get<int>();
    if (m.version < 1) fail(where, "\"version\" " + std::to_string(m.version) + " is invalid");
    if (m.version > kFormatVersion) {
        fail(where, "recording format version " + std::to_string(m.version) +
                        " is newer than this seampos reads (up to " +
                        std::to_string(kFormatVersion) + "); upgrade seampos");
    }
    m.created_by = optional_string(j, "created_by", where).value_or("");
}

}  // namespace

Manifest parse_manifest(std::string_view json_text, const std::string& where) {
    json j;
    try {
        j = json::parse(json_text);
    } catch (const json::parse_error& e) {
        fail(where, std::string("invalid JSON: ") + e.what());
    }
    if (!j.is_object()) fail(where, "the manifest must be a JSON object");
    Manifest m;
    parse_header(j, where, m);
    if (auto it = j.find("origin"); it != j.end() && !it->is_null()) {
        if (!it->is_object()) fail(where, "\"origin\" must be an object");
        GeoOrigin o;
        o.lat_deg = required_number(*it, "lat_deg", where + ": origin");
        o.lon_deg = required_number(*it, "lon_deg", where + ": origin");
        if (it->contains("h_m")) o.h_m = required_number(*it, "h_m", where + ": origin");
        m.origin = o;
    }
    auto devices = j.find("devices");
    if (devices == j.end() || !devices->is_array()) fail(where, "\"devices\" must be an array");
    for (std::size_t i = 0; i < devices->size(); ++i) {
        DeviceEntry d = parse_device((*devices)[i], i, where);
        if (m.find_device(d.id) != nullptr) fail(where, "device \"" + d.id + "\" listed twice");
        m.devices.push_back(std::move(d));
    }
    m.truth = optional_string(j, "truth", where);
    m.aps = optional_string(j, "aps", where);
    return m;
}

Manifest read_manifest(const fs::path& dir) {
    const fs::path file = dir / kManifestFile;
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        throw RecordingError(file.string() + ": cannot open (" + std::strerror(errno) +
                             "); is " + dir.string() + " a seampos recording folder?");
    }
    std::ostringstream text;
    text << in.rdbuf();
    return parse_manifest(text.str(), file.string());
}

std::string manifest_to_json(const Manifest& m) {
    nlohmann::ordered_json j;
    j["format"] = kFormatName;
    j["version"] = m.version;
    j["created_by"] = m.created_by;
    if (m.origin) {
        j["origin"] = {{"lat_deg", m.origin->lat_deg}, {"lon_deg", m.origin->lon_deg},
                       {"h_m", m.origin->h_m}};
    }
    j["devices"] = nlohmann::ordered_json::array();
    for (const auto& d : m.devices) {
        nlohmann::ordered_json dj;
        dj["id"] = d.id;
        dj["bd_addr"] = d.bd_addr ? nlohmann::ordered_json(hal::to_string(*d.bd_addr)) : nullptr;
        dj["wifi_mac"] = d.wifi_mac ? nlohmann::ordered_json(hal::to_string(*d.wifi_mac)) : nullptr;
        dj["streams"] = d.streams;
        if (d.nmea_initial_date) dj["nmea"] = {{"initial_date", format_iso_date(*d.nmea_initial_date)}};
        j["devices"].push_back(std::move(dj));
    }
    if (m.truth) j["truth"] = *m.truth;
    if (m.aps) j["aps"] = *m.aps;
    return j.dump(2) + "\n";
}

void write_manifest(const fs::path& dir, const Manifest& m) {
    const fs::path file = dir / kManifestFile;
    const fs::path tmp = dir / (std::string(kManifestFile) + ".tmp");
    const std::string text = manifest_to_json(m);
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        out.flush();
        if (!out) throw RecordingError(tmp.string() + ": cannot write (" + std::strerror(errno) + ")");
    }
    std::error_code ec;
    fs::rename(tmp, file, ec);
    if (ec) throw RecordingError(file.string() + ": cannot replace: " + ec.message());
}

}  // namespace seampos::drivers::replay
