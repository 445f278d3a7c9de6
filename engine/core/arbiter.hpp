// The arbiter: of the candidate fixes the modules produce for one device, the
// one published. GNSS is always published; another module's candidate is
// published when the device has no recent GNSS fix, or when the candidate's
// horizontal σ is smaller (docs/engine.md "The arbiter"). The SILS and UNILS
// rules join this one as their modules land.
#pragma once

#include <map>
#include <string>

#include "engine/core/fix.hpp"

namespace seampos::engine {

class Arbiter {
public:
    // gnss_fresh_s: a GNSS fix at most this old (UTC) still competes.
    explicit Arbiter(double gnss_fresh_s) : gnss_fresh_s_(gnss_fresh_s) {}

    // A published GNSS fix: the comparison for the device's later candidates.
    void note_gnss(const Fix& fix) { last_gnss_[fix.device] = fix; }
    // Whether a non-GNSS module's candidate is published.
    bool publishes(const Fix& candidate) const;

private:
    double gnss_fresh_s_;
    std::map<std::string, Fix> last_gnss_;  // by device
};

}  // namespace seampos::engine
