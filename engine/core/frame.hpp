// Local East-North-Up frame anchored at a WGS84 origin (GeographicLib).
#pragma once

#include <Eigen/Core>
#include <GeographicLib/LocalCartesian.hpp>

namespace seampos::engine {

struct Geodetic {
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double h_m = 0.0;  // height above the WGS84 ellipsoid

    bool operator==(const Geodetic&) const = default;
};

class LocalFrame {
public:
    explicit LocalFrame(const Geodetic& origin);
    Eigen::Vector3d to_enu(const Geodetic& g) const;
    Geodetic to_geodetic(const Eigen::Vector3d& enu_m) const;
    const Geodetic& origin() const { return origin_; }

private:
    Geodetic origin_;
    GeographicLib::LocalCartesian proj_;
};

}  // namespace seampos::engine
