// [engine]: engine::EngineConfig (engine/engine.hpp). Its own key is the
// frame origin; each module's settings are the sub-table named like the field
// that holds them: [engine.gnss], [engine.time], [engine.wifi].
#include "daemon/config/table_reader.hpp"

namespace seampos::daemon::config_detail {
namespace {

void read_origin(TableReader& r, std::optional<engine::Geodetic>& origin) {
    const toml::node* node = r.table().get("origin");
    auto o = r.subtable("origin");
    if (!o) return;
    engine::Geodetic g;
    for (const char* k : {"lat_deg", "lon_deg", "h_m"}) {
        if (o->table().get(k) == nullptr) r.fail(*node, "origin", std::string("missing '") + k + "'");
    }
    o->number("lat_deg", g.lat_deg, -90.0, 90.0);
    o->number("lon_deg", g.lon_deg, -180.0, 180.0);
    o->number("h_m", g.h_m, -12000.0, 100000.0);
    o->finish();
    origin = g;
}

}  // namespace

void read_engine(TableReader r, engine::EngineConfig& e) {
    read_origin(r, e.origin);
    if (auto t = r.subtable("gnss")) read_gnss(*t, e.gnss);
    if (auto t = r.subtable("time")) read_time(*t, e.time);
    if (auto t = r.subtable("wifi")) read_wifi(*t, e.wifi);
    r.finish();
}

}  // namespace seampos::daemon::config_detail
