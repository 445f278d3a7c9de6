#include "tools/import_nmea.hpp"

#include <algorithm>
#include <array>

#include "drivers/replay/recording.hpp"
#include "tools/nmea_writer.hpp"

namespace seampos::tools {

namespace {

constexpr std::int64_t kNsPerDay = 86'400'000'000'000;

// "hhmmss" or "hhmmss.f..." -> ns since midnight.
std::optional<std::int64_t> parse_tod(std::string_view f) {
    if (f.size() < 6) return std::nullopt;
    for (std::size_t i = 0; i < 6; ++i) {
        if (f[i] < '0' || f[i] > '9') return std::nullopt;
    }
    auto two = [&](std::size_t i) { return (f[i] - '0') * 10 + (f[i + 1] - '0'); };
    const int hh = two(0);
    const int mm = two(2);
    const int ss = two(4);
    if (hh > 23 || mm > 59 || ss > 60) return std::nullopt;
    std::int64_t frac_ns = 0;
    if (f.size() > 6) {
        if (f[6] != '.') return std::nullopt;
        std::int64_t scale = 100'000'000;
        for (std::size_t i = 7; i < f.size(); ++i) {
            if (f[i] < '0' || f[i] > '9') return std::nullopt;
            frac_ns += (f[i] - '0') * scale;
            scale /= 10;
        }
    }
    return ((hh * 60LL + mm) * 60LL + ss) * 1'000'000'000LL + frac_ns;
}

std::string_view field(std::string_view body, std::size_t index) {
    std::size_t pos = 0;
    for (std::size_t i = 0; i < index; ++i) {
        pos = body.find(',', pos);
        if (pos == std::string_view::npos) return {};
        ++pos;
    }
    return body.substr(pos, body.find(',', pos) - pos);
}

}  // namespace

std::optional<std::int64_t> sentence_time_of_day_ns(std::string_view line) {
    if (!nmea::checksum_ok(line)) return std::nullopt;
    const std::string_view body = line.substr(1, line.rfind('*') - 1);
    const std::string_view address = field(body, 0);
    if (address.size() != 5 || address[0] == 'P') return std::nullopt;
    const std::string_view type = address.substr(2);
    static constexpr std::array<std::string_view, 7> kTimeInField1{"GGA", "RMC", "ZDA", "GST",
                                                                  "GNS", "GBS", "GRS"};
    if (type == "GLL") return parse_tod(field(body, 5));
    if (std::find(kTimeInField1.begin(), kTimeInField1.end(), type) != kTimeInField1.end()) {
        return parse_tod(field(body, 1));
    }
    return std::nullopt;
}

namespace {

// The clock of the import rule (see the header).
class ImportClock {
public:
    explicit ImportClock(const ImportOptions& o) : o_(o) {}
    std::int64_t next(std::optional<std::int64_t> tod) {
        const std::int64_t candidate = started_ ? last_ + o_.step_ns : o_.t0_ns;
        std::int64_t t = candidate;
        if (tod && !have_ref_) {
            have_ref_ = true;
            ref_tod_ = *tod;
            ref_t_ = candidate;
            last_tod_ = *tod;
        } else if (tod) {
            if (*tod < last_tod_ - kNsPerDay / 2) ++days_;
            last_tod_ = *tod;
            t = std::max(candidate, ref_t_ + (*tod + days_ * kNsPerDay - ref_tod_));
        }
        started_ = true;
        last_ = t;
        return t;
    }

private:
    const ImportOptions& o_;
    bool started_ = false;
    bool have_ref_ = false;
    std::int64_t last_ = 0;
    std::int64_t ref_tod_ = 0;
    std::int64_t ref_t_ = 0;
    std::int64_t last_tod_ = 0;
    std::int64_t days_ = 0;
};

}  // namespace

ImportedLog import_nmea_log(std::string_view text, const ImportOptions& options) {
    ImportedLog out;
    ImportClock clock(options);
    std::size_t pos = 0;
    while (pos < text.size()) {
        auto lf = text.find('\n', pos);
        if (lf == std::string_view::npos) lf = text.size();
        std::string_view line = text.substr(pos, lf - pos);
        pos = lf + 1;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (line.empty()) {
            ++out.blank_lines;
            continue;
        }
        if (line.front() == '#') {
            ++out.comment_lines;
            constexpr std::string_view kDate = "# Date:";
            if (line.starts_with(kDate)) {
                std::string_view v = line.substr(kDate.size());
                while (!v.empty() && v.front() == ' ') v.remove_prefix(1);
                while (!v.empty() && v.back() == ' ') v.remove_suffix(1);
                if (auto d = drivers::replay::parse_iso_date(v)) out.initial_date = d;
            }
            continue;
        }
        out.records.push_back({clock.next(sentence_time_of_day_ns(line)), std::string(line)});
    }
    return out;
}

void write_imported(const ImportedLog& log, const ImportOptions& options,
                    const std::filesystem::path& out) {
    drivers::replay::RecordingWriter writer(out, "seampos import-nmea");
    writer.add_device(options.device);
    if (log.initial_date) writer.set_nmea_initial_date(options.device, *log.initial_date);
    for (const auto& r : log.records) {
        writer.on_raw(options.device, drivers::replay::kNmeaFile, hal::mono_from_ns(r.t_mono_ns), r.bytes);
    }
    writer.flush();
    if (writer.counters().write_errors != 0) {
        throw drivers::replay::RecordingError(out.string() + ": writing the recording failed");
    }
}

}  // namespace seampos::tools
