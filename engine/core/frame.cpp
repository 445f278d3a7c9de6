#include "engine/core/frame.hpp"

namespace seampos::engine {

LocalFrame::LocalFrame(const Geodetic& origin)
    : origin_(origin), proj_(origin.lat_deg, origin.lon_deg, origin.h_m) {}

Eigen::Vector3d LocalFrame::to_enu(const Geodetic& g) const {
    Eigen::Vector3d enu;
    proj_.Forward(g.lat_deg, g.lon_deg, g.h_m, enu.x(), enu.y(), enu.z());
    return enu;
}

Geodetic LocalFrame::to_geodetic(const Eigen::Vector3d& enu_m) const {
    Geodetic g;
    proj_.Reverse(enu_m.x(), enu_m.y(), enu_m.z(), g.lat_deg, g.lon_deg, g.h_m);
    return g;
}

}  // namespace seampos::engine
