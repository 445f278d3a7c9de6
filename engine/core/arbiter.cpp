#include "engine/core/arbiter.hpp"

namespace seampos::engine {

bool Arbiter::publishes(const Fix& candidate) const {
    const auto g = last_gnss_.find(candidate.device);
    if (g == last_gnss_.end() || !g->second.t_utc || !candidate.t_utc) return true;
    const double age_s = hal::seconds_between(hal::to_ns(*g->second.t_utc), hal::to_ns(*candidate.t_utc));
    const bool gnss_fresh = age_s <= gnss_fresh_s_;
    return !(gnss_fresh && horizontal_sigma_m(g->second.cov_enu_m2) <= horizontal_sigma_m(candidate.cov_enu_m2));
}

}  // namespace seampos::engine
