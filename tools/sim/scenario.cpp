// Scenario files: TOML with `base = "other"` inheritance (deep merge), strict keys,
// and the search path for bundled scenarios. docs/simulator.md documents every key.
#include "tools/sim/scenario.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "tools/sim/core_scenario_items.hpp"
#include "tools/sim/core_toml.hpp"
#include "tools/sim/scenario_parse.hpp"

namespace seampos::sim {

const char* to_string(ErrorModel m) {
    switch (m) {
        case ErrorModel::Thesis: return "thesis";
        case ErrorModel::Realistic: return "realistic";
    }
    return "thesis";
}

namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw ScenarioError(file.string() + ": cannot open");
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

toml::table parse_toml(std::string_view text, const std::string& where) {
    try {
        return toml::parse(text, where);
    } catch (const toml::parse_error& e) {
        throw ScenarioError(where + ":" + std::to_string(e.source().begin.line) + ": " +
                            std::string(e.description()));
    }
}

// Tables merge key by key (recursively); any other value, arrays of tables
// included, replaces the base's value wholesale.
void deep_merge(toml::table& into, const toml::table& over) {
    for (auto&& [key, value] : over) {
        auto* dst = into.get(key);
        if (value.is_table() && dst != nullptr && dst->is_table()) {
            deep_merge(*dst->as_table(), *value.as_table());
            continue;
        }
        value.visit([&, k = key](const auto& v) { into.insert_or_assign(k, v); });
    }
}

fs::path base_file(const fs::path& dir, const std::string& base) {
    fs::path p = dir / base;
    if (p.extension() != ".toml") p += ".toml";
    return p;
}

// Parses `text` and, if it names a base, the chain of bases below it.
toml::table resolve_bases(std::string_view text, const std::string& where, const fs::path& dir,
                          std::set<fs::path>& seen) {
    toml::table table = parse_toml(text, where);
    const auto* base = table.get("base");
    if (base == nullptr) return table;
    if (!base->is_string()) throw ScenarioError(where + ": base: expected a scenario name");
    if (dir.empty()) throw ScenarioError(where + ": base: no folder to look for the base scenario in");
    const fs::path file = base_file(dir, base->as_string()->get());
    const fs::path key = fs::weakly_canonical(file);
    if (!seen.insert(key).second) throw ScenarioError(where + ": base: inheritance loop through " + file.string());
    if (!fs::exists(file)) throw ScenarioError(where + ": base: " + file.string() + " does not exist");
    toml::table merged = resolve_bases(read_text(file), file.string(), file.parent_path(), seen);
    table.erase("base");
    deep_merge(merged, table);
    return merged;
}

std::int64_t parse_utc_start(TomlReader& r) {
    const auto* n = r.take("utc_start");
    if (n == nullptr) return Scenario{}.utc_start_ns;
    std::optional<toml::date_time> dt;
    if (const auto* v = n->as_date_time()) dt = v->get();
    if (!dt && n->is_string()) {
        // An RFC 3339 string is TOML's offset date-time; let the TOML parser read it.
        try {
            const auto t = toml::parse("t = " + n->as_string()->get());
            if (const auto* v = t.get("t"); v != nullptr && v->is_date_time()) dt = v->as_date_time()->get();
        } catch (const toml::parse_error&) {
        }
    }
    if (!dt || !dt->offset) r.fail("utc_start", "expected an RFC 3339 time with an offset, e.g. 2015-04-13T08:00:00Z");
    using namespace std::chrono;
    const sys_days date = year_month_day{year{static_cast<int>(dt->date.year)}, month{dt->date.month}, std::chrono::day{dt->date.day}};
    const auto tod = hours{dt->time.hour} + minutes{dt->time.minute} + seconds{dt->time.second} +
                     nanoseconds{dt->time.nanosecond} - minutes{dt->offset->minutes};
    return duration_cast<nanoseconds>(date.time_since_epoch() + tod).count();
}

void read_header(TomlReader& r, Scenario& s) {
    r.str("name", s.name);
    r.str("title", s.title);
    r.str("reproduces", s.reproduces);
    r.str("notes", s.notes);
    r.number("duration_s", s.duration_s, 1.0, 7 * 86400.0);
    r.number("truth_rate_hz", s.truth_rate_hz, 0.1, 100.0);
    std::int64_t seed = 0;
    if (r.integer("seed", seed, 0, INT64_MAX)) s.seed = static_cast<std::uint64_t>(seed);
    std::string model;
    if (r.str("error_model", model)) {
        if (model == "thesis") s.error_model = ErrorModel::Thesis;
        else if (model == "realistic") s.error_model = ErrorModel::Realistic;
        else r.fail("error_model", "expected \"thesis\" or \"realistic\"");
    }
    s.utc_start_ns = parse_utc_start(r);
    if (const auto* o = r.table("origin")) {
        TomlReader ro(*o, r.where(), "origin");
        if (!ro.number("lat_deg", s.origin.lat_deg, -90.0, 90.0)) ro.fail("lat_deg", "required");
        if (!ro.number("lon_deg", s.origin.lon_deg, -180.0, 180.0)) ro.fail("lon_deg", "required");
        ro.number("h_m", s.origin.h_m, -1000.0, 10000.0);
        ro.finish();
    }
    if (const auto* t = r.table("radio")) {
        TomlReader rr(*t, r.where(), "radio");
        rr.number("lc_db", s.radio.lc_db, 0.0, 100.0);
        rr.number("thick_wall_db", s.radio.thick_wall_db, 0.0, 100.0);
        rr.number("thin_wall_db", s.radio.thin_wall_db, 0.0, 100.0);
        rr.finish();
    }
}

// Cross-references the per-item parsers cannot see: piconet members and GNSS zones.
void check_references(const Scenario& s, const std::string& where) {
    std::set<std::string> ids;
    for (const auto& d : s.devices) ids.insert(d.id);
    for (const auto& piconet : s.bt.piconets) {
        for (const auto& id : piconet) {
            if (!ids.contains(id)) throw ScenarioError(where + ": bt.piconets: unknown device '" + id + "'");
        }
    }
    for (const auto& zone_model : s.gnss.zones) {
        const std::string& zone = zone_model.first;  // named: clang 14 cannot capture a structured binding
        const bool known = zone == "outdoor" || std::any_of(s.zones.begin(), s.zones.end(),
                                                            [&](const Zone& z) { return z.name == zone; });
        if (!known) throw ScenarioError(where + ": gnss.zone." + zone + ": no [[zone]] of that name");
    }
}

Scenario build_scenario(const toml::table& table, const std::string& where) {
    Scenario s;
    TomlReader r(table, where);
    read_header(r, s);
    read_world_items(r, s);
    read_devices(r, s);
    s.gnss = parse_gnss_spec(r.table("gnss"), where);
    s.wifi = parse_wifi_spec(r.table("wifi"), where);
    s.bt = parse_bt_spec(r.table("bt"), where);
    s.imu = parse_imu_spec(r.table("imu"), where);
    for (std::size_t i = 0; const auto* t : r.tables("thesis")) {
        TomlReader rt(*t, where, "thesis[" + std::to_string(i++) + "]");
        ThesisRow row;
        if (!rt.str("label", row.label)) rt.fail("label", "required");
        if (!rt.str("metric", row.metric)) rt.fail("metric", "required");
        if (!rt.number("value", row.value, -1e12, 1e12)) rt.fail("value", "required");
        rt.finish();
        s.thesis.push_back(std::move(row));
    }
    r.finish();
    check_references(s, where);
    std::ostringstream text;
    text << table << "\n";
    s.toml_text = text.str();
    return s;
}

}  // namespace

Scenario parse_scenario(std::string_view toml_text, const std::string& where,
                        const std::filesystem::path& dir_for_base) {
    std::set<fs::path> seen;
    const toml::table merged = resolve_bases(toml_text, where, dir_for_base, seen);
    Scenario s = build_scenario(merged, where);
    if (s.name.empty()) s.name = fs::path(where).stem().string();
    return s;
}

Scenario load_scenario(const std::filesystem::path& file) {
    // The file stem names it unless the file says otherwise (a recording's scenario.toml copy does).
    const std::string where = file.string();
    // A bare file name ("short.toml") lives in the current folder: its bases too.
    const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
    Scenario s = parse_scenario(read_text(file), where, dir);
    s.file = file;
    return s;
}

std::vector<std::filesystem::path> scenario_search_path() {
    std::vector<fs::path> dirs;
    if (const char* env = std::getenv("SEAMPOS_SCENARIO_DIR"); env != nullptr && *env != '\0') {
        std::string_view rest(env);
        while (!rest.empty()) {
            const auto colon = rest.find(':');
            const auto part = rest.substr(0, colon);
            if (!part.empty()) dirs.emplace_back(part);
            rest = colon == std::string_view::npos ? std::string_view{} : rest.substr(colon + 1);
        }
    }
    if (fs::is_directory(SEAMPOS_SOURCE_SCENARIOS)) dirs.emplace_back(SEAMPOS_SOURCE_SCENARIOS);
    dirs.emplace_back(SEAMPOS_INSTALLED_SCENARIOS);
    return dirs;
}

std::filesystem::path find_scenario(const std::string& file_or_name) {
    const fs::path p(file_or_name);
    if (p.extension() == ".toml" || file_or_name.find('/') != std::string::npos) {
        if (!fs::is_regular_file(p)) throw ScenarioError(file_or_name + ": no such scenario file");
        return p;
    }
    std::string tried;
    for (const auto& dir : scenario_search_path()) {
        const fs::path f = dir / (file_or_name + ".toml");
        if (fs::is_regular_file(f)) return f;
        tried += (tried.empty() ? "" : ", ") + dir.string();
    }
    throw ScenarioError(file_or_name + ": no such scenario (looked in " + tried + "; seampos sim --list names them)");
}

std::vector<ScenarioListing> list_scenarios() {
    std::vector<ScenarioListing> out;
    std::set<std::string> seen;
    for (const auto& dir : scenario_search_path()) {
        if (!fs::is_directory(dir)) continue;
        std::vector<fs::path> files;
        for (const auto& e : fs::directory_iterator(dir)) {
            if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
        }
        std::sort(files.begin(), files.end());
        for (const auto& f : files) {
            if (!seen.insert(f.stem().string()).second) continue;  // an earlier folder wins
            const Scenario s = load_scenario(f);
            out.push_back({s.name, s.title, s.reproduces});
        }
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
    return out;
}

}  // namespace seampos::sim
