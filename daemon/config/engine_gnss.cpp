// [engine.gnss]: the error model of receiver fixes (engine::GnssErrorModel,
// engine/core/gnss_fix.hpp); keys are its field names.
#include "daemon/config/table_reader.hpp"

namespace seampos::daemon::config_detail {

void read_gnss(TableReader r, engine::GnssErrorModel& g) {
    r.number("uere_m", g.uere_m, 0.01, 1000.0);
    r.number("uere_dgps_m", g.uere_dgps_m, 0.01, 1000.0);
    r.number("default_hdop", g.default_hdop, 0.1, 100.0);
    r.number("vdop_over_hdop", g.vdop_over_hdop, 0.1, 20.0);
    r.finish();
}

}  // namespace seampos::daemon::config_detail
