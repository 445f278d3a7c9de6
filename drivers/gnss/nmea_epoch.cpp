#include "drivers/gnss/nmea_epoch.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <system_error>
#include <type_traits>
#include <utility>

namespace seampos::drivers::gnss {
namespace {

using std::chrono::year_month_day;
using namespace std::chrono_literals;

template <class T>
const T* as(const nmea::Sentence& s) {
    return std::get_if<T>(&s);
}

// Sentence types that carry a time-of-day field (even when it is empty).
bool has_time_field(const nmea::Sentence& s) {
    return !(as<nmea::Gsa>(s) || as<nmea::Gsv>(s) || as<nmea::Vtg>(s));
}

template <class T>
void fill(std::optional<T>& dst, const std::optional<T>& src) {
    if (!dst && src) dst = src;
}

// NMEA before 4.10 reports GLONASS under GP/GN with PRNs 65..96.
std::string gnss_of(const std::string& gnss, int prn) {
    if ((gnss == "GP" || gnss == "GN") && prn >= 65 && prn <= 96) return "GL";
    return gnss;
}

std::string gnss_of_system_id(int id) {
    static constexpr std::array<const char*, 7> kNames{"", "GP", "GL", "GA", "GB", "GQ", "GI"};
    return id >= 1 && id <= 6 ? kNames[static_cast<std::size_t>(id)] : "";
}

bool same_gnss(const std::string& a, const std::string& b) {
    return a.empty() || b.empty() || a == "GN" || b == "GN" || a == b;
}

// What the sentences of one epoch say about the fix mode, gathered in one pass.
struct ModeEvidence {
    std::optional<int> gsa_fix_type;  // the best of the epoch's GSAs
    bool gga = false;
    bool gga_valid = false;
    bool rmc = false;
    bool rmc_valid = false;
    bool gns = false;
    bool gns_valid = false;
    bool gll = false;
    bool gll_valid = false;
};

// gpsd's rules, as its regression outputs show them: a GSA "no fix" wins; a
// valid GGA/GNS with an altitude is 3D even when GSA says 2D (receivers often
// lag in GSA); otherwise GSA's type; otherwise a valid GGA/GNS/RMC/GLL is 2D
// and an invalid one is no fix.
hal::FixMode decide_mode(const ModeEvidence& e, bool has_alt) {
    const bool gsa_ok = e.gsa_fix_type && *e.gsa_fix_type >= 1 && *e.gsa_fix_type <= 3;
    if (gsa_ok && *e.gsa_fix_type == 1) return hal::FixMode::NoFix;
    if ((e.gga_valid || e.gns_valid) && has_alt) return hal::FixMode::Fix3D;
    if (gsa_ok) return static_cast<hal::FixMode>(*e.gsa_fix_type);
    if (e.gga_valid || e.gns_valid || e.rmc_valid || e.gll_valid) return hal::FixMode::Fix2D;
    if (e.gga || e.gns || e.rmc || e.gll) return hal::FixMode::NoFix;
    return hal::FixMode::Unknown;
}

class FixBuilder {
public:
    void add(const nmea::Sentence& s) {
        std::visit([this](const auto& x) { on(x); }, s);
    }
    hal::GnssFix fix;
    ModeEvidence evidence;
    std::vector<hal::SatelliteInView> sats;
    std::vector<std::pair<std::string, int>> used;  // (gnss or "", prn) from GSAs
    bool sky_seen = false;
    std::optional<double> gsa_pdop, gsa_hdop, gsa_vdop;

private:
    void position(const std::optional<double>& lat, const std::optional<double>& lon) {
        if (!fix.lat_deg && lat && lon) {
            fix.lat_deg = lat;
            fix.lon_deg = lon;
        }
    }
    void on(const nmea::Gga& g) {
        evidence.gga = true;
        fix.quality = g.quality;
        if (!g.quality || *g.quality == hal::GnssQuality::Invalid) return;
        evidence.gga_valid = true;
        position(g.lat_deg, g.lon_deg);
        fill(fix.alt_msl_m, g.alt_msl_m);
        fill(fix.geoid_sep_m, g.geoid_sep_m);
        fill(fix.sats_used, g.sats_used);
        fill(fix.hdop, g.hdop);
    }
    void on(const nmea::Rmc& r) {
        evidence.rmc = true;
        if (!r.valid) return;
        evidence.rmc_valid = true;
        position(r.lat_deg, r.lon_deg);
        fill(fix.speed_mps, r.speed_mps);
        fill(fix.track_deg, r.track_deg);
        fill(fix.magvar_deg, r.magvar_deg);
    }
    void on(const nmea::Gsa& g) {
        sky_seen = true;
        if (g.fix_type) {
            evidence.gsa_fix_type = std::max(evidence.gsa_fix_type.value_or(0), *g.fix_type);
        }
        fill(gsa_pdop, g.pdop);
        fill(gsa_hdop, g.hdop);
        fill(gsa_vdop, g.vdop);
        const std::string gnss = g.system_id ? gnss_of_system_id(*g.system_id)
                                             : nmea::gnss_of_talker(g.talker);
        for (int prn : g.prns) used.emplace_back(gnss_of(gnss, prn), prn);
    }
    void on(const nmea::Gsv& g) {
        sky_seen = true;
        for (const hal::SatelliteInView& s : g.satellites) {
            const std::string gnss = gnss_of(s.gnss, s.prn);
            auto same = [&](const hal::SatelliteInView& o) {
                return o.prn == s.prn && o.gnss == gnss;
            };
            // Multi-signal receivers list a satellite once per signal: keep one.
            if (std::find_if(sats.begin(), sats.end(), same) != sats.end()) continue;
            sats.push_back(s);
            sats.back().gnss = gnss;
        }
    }
    void on(const nmea::Gst& g) {
        if (!fix.errors) fix.errors = g.errors;
    }
    void on(const nmea::Zda&) {}
    void on(const nmea::Vtg& v) {
        if (v.mode_indicator == 'N') return;
        fill(fix.speed_mps, v.speed_mps);
        fill(fix.track_deg, v.track_deg);
    }
    void on(const nmea::Gll& g) {
        evidence.gll = true;
        if (!g.valid) return;
        evidence.gll_valid = true;
        position(g.lat_deg, g.lon_deg);
    }
    void on(const nmea::Gns& g) {
        evidence.gns = true;
        if (!g.valid()) return;
        evidence.gns_valid = true;
        position(g.lat_deg, g.lon_deg);
        fill(fix.alt_msl_m, g.alt_msl_m);
        fill(fix.geoid_sep_m, g.geoid_sep_m);
        fill(fix.sats_used, g.sats_used);
        fill(fix.hdop, g.hdop);
    }
};

hal::GnssSky build_sky(FixBuilder& b, const hal::GnssFix& fix) {
    hal::GnssSky sky;
    sky.t_rx = fix.t_rx;
    sky.t_utc = fix.t_utc;
    for (hal::SatelliteInView& s : b.sats) {
        s.used = std::any_of(b.used.begin(), b.used.end(), [&](const auto& u) {
            return u.second == s.prn && same_gnss(u.first, s.gnss);
        });
    }
    sky.satellites = std::move(b.sats);
    sky.hdop = b.gsa_hdop ? b.gsa_hdop : fix.hdop;
    sky.vdop = b.gsa_vdop;
    sky.pdop = b.gsa_pdop;
    return sky;
}

}  // namespace

std::optional<year_month_day> parse_iso_date(std::string_view text) {
    int parts[3] = {0, 0, 0};
    const char* p = text.data();
    const char* end = text.data() + text.size();
    for (int i = 0; i < 3; ++i) {
        const auto [next, ec] = std::from_chars(p, end, parts[i]);
        if (ec != std::errc{}) return std::nullopt;
        p = next;
        if (i < 2) {
            if (p == end || *p != '-') return std::nullopt;
            ++p;
        }
    }
    if (parts[1] < 1 || parts[2] < 1) return std::nullopt;
    const year_month_day d{std::chrono::year{parts[0]},
                           std::chrono::month{static_cast<unsigned>(parts[1])},
                           std::chrono::day{static_cast<unsigned>(parts[2])}};
    if (!d.ok()) return std::nullopt;
    return d;
}

EpochAssembler::EpochAssembler(EpochOptions options)
    : options_(std::move(options)),
      last_date_(options_.initial_date) {}

// GPS week-number rollover (every 1024 weeks; last on 2019-04-07) makes old
// firmware report dates 1024 weeks early. With a reference date (initial_date)
// the date is moved forward by the whole number of rollovers that brings it
// closest to the reference; else, with a rollover_floor, forward until it is
// not before the floor; else the receiver's date is taken as it is.
year_month_day EpochAssembler::fix_rollover(year_month_day d) const {
    constexpr std::chrono::weeks kRollover{1024};
    const std::chrono::sys_days raw{d};
    if (options_.initial_date) {
        const std::chrono::sys_days ref{*options_.initial_date};
        std::chrono::sys_days best = raw;
        for (int k = 1; k <= 3; ++k) {
            const std::chrono::sys_days cand = raw + k * kRollover;
            if (std::chrono::abs(cand - ref) < std::chrono::abs(best - ref)) best = cand;
        }
        return year_month_day{best};
    }
    std::chrono::sys_days out = raw;
    if (!options_.rollover_floor) return d;
    const std::chrono::sys_days floor{*options_.rollover_floor};
    for (int k = 0; k < 3 && out < floor; ++k) out += kRollover;
    return year_month_day{out};
}

std::optional<year_month_day> EpochAssembler::epoch_date(const Epoch& epoch) {
    const nmea::DateField* own = nullptr;
    bool malformed = false;
    for (const nmea::Sentence& s : epoch.sentences) {
        const nmea::DateField* d = nullptr;
        if (const auto* r = as<nmea::Rmc>(s)) d = &r->date;
        if (const auto* z = as<nmea::Zda>(s)) d = &z->date;
        if (d == nullptr) continue;
        malformed = malformed || d->malformed;
        if (d->date && own == nullptr) own = d;
    }
    std::optional<year_month_day> date;
    if (own != nullptr) {
        date = fix_rollover(*own->date);
    } else if (malformed) {
        return std::nullopt;  // the receiver's date is garbled: do not guess one
    } else if (last_date_) {
        date = last_date_;
        // Only the time of day moved: it went back by more than half a day => midnight passed.
        if (epoch.tod && last_tod_ && *epoch.tod + std::chrono::hours{12} < *last_tod_) {
            date = year_month_day{std::chrono::sys_days{*date} + std::chrono::days{1}};
        }
    }
    if (date && epoch.tod) {
        last_date_ = date;
        last_tod_ = epoch.tod;
    }
    return date;
}

void EpochAssembler::finish(Epoch& epoch, std::vector<hal::Measurement>& out) {
    if (epoch.empty()) return;
    FixBuilder b;
    for (const nmea::Sentence& s : epoch.sentences) b.add(s);
    hal::GnssFix& fix = b.fix;
    fix.t_rx = epoch.t_rx;
    const std::optional<year_month_day> date = epoch_date(epoch);
    if (date && epoch.tod) {
        fix.t_utc = hal::UtcTime{std::chrono::sys_days{*date}.time_since_epoch() + *epoch.tod};
    }
    fix.mode = decide_mode(b.evidence, fix.alt_msl_m.has_value());
    fix.pdop = b.gsa_pdop;
    fix.vdop = b.gsa_vdop;
    fill(fix.hdop, b.gsa_hdop);
    const bool sky = b.sky_seen;
    out.emplace_back(fix);
    if (sky) out.emplace_back(build_sky(b, fix));
}

void EpochAssembler::push(nmea::Sentence sentence, hal::MonoTime t_rx,
                          std::vector<hal::Measurement>& out) {
    std::string key = nmea::sentence_key(sentence);
    if (const auto* g = as<nmea::Gsv>(sentence); g && g->index != g->total) key += '~';
    const std::optional<nmea::TimeOfDay> tod = nmea::time_of(sentence);
    const bool timed_type = has_time_field(sentence);
    const auto has_key = [&](const Epoch& e) {
        return std::any_of(e.sentences.begin(), e.sentences.end(),
                           [&](const nmea::Sentence& s) { return nmea::sentence_key(s) == key; });
    };
    if (tod && current_.tod && *current_.tod != *tod) {
        cycle_end_ = current_.last_key;  // the previous cycle ended with this sentence
        finish(current_, out);
        current_ = {};
        current_.tod = tod;
        emitted_.reset();
    } else if (tod && !current_.tod) {
        const bool timeless_fix = std::any_of(current_.sentences.begin(), current_.sentences.end(),
                                              has_time_field);
        if (emitted_ && emitted_->tod == tod && !timeless_fix) {
            // Emitted too early: the cycle goes on past the sentence we took as its end.
            cycle_end_.reset();
            Epoch merged = std::move(*emitted_);
            for (nmea::Sentence& s : current_.sentences) merged.sentences.push_back(std::move(s));
            current_ = std::move(merged);
        } else if (timeless_fix) {
            finish(current_, out);  // a time-less fix report (receiver without time yet)
            current_ = {};
        }
        emitted_.reset();
        current_.tod = tod;
    } else if (!tod && timed_type && !current_.tod && has_key(current_)) {
        finish(current_, out);  // repeated time-less sentence: a new time-less epoch
        current_ = {};
    }
    if (current_.sentences.size() >= options_.max_sentences_per_epoch) {
        ++dropped_;
        return;
    }
    current_.sentences.push_back(std::move(sentence));
    current_.t_rx = t_rx;
    current_.last_key = key;
    if (cycle_end_ && key == *cycle_end_ && current_.tod) {
        finish(current_, out);
        emitted_ = std::move(current_);
        current_ = {};
    }
}

void EpochAssembler::flush(std::vector<hal::Measurement>& out) {
    finish(current_, out);
    current_ = {};
    emitted_.reset();
}

}  // namespace seampos::drivers::gnss
