#include "tools/sim/imu_iio.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "drivers/imu/iio_files.hpp"
#include "tools/sim/scenario.hpp"

namespace seampos::sim {

namespace {

namespace iio = drivers::imu;

// bmi160_accel_scale[] / bmi160_gyro_scale[] of the kernel driver: micro-units per LSB.
struct RangeScale {
    int range;
    int micro;
};
constexpr RangeScale kAccelScales[] = {{2, 598}, {4, 1197}, {8, 2394}, {16, 4788}};
constexpr RangeScale kGyroScales[] = {{125, 66}, {250, 133}, {500, 266}, {1000, 532}, {2000, 1065}};

template <std::size_t N>
int micro_scale(const RangeScale (&table)[N], int range, const char* what) {
    for (const auto& r : table) {
        if (r.range == range) return r.micro;
    }
    throw ScenarioError(std::string("imu: ") + what + ": " + std::to_string(range) + " is not a bmi160 range");
}

// IIO_VAL_INT_PLUS_MICRO, as sysfs prints scales and frequencies: "<int>.<6 digits>\n".
std::string int_plus_micro(long long micro) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%lld.%06lld\n", micro / 1'000'000, micro % 1'000'000);
    return buf;
}

void add_channel(iio::IioFiles& f, const std::string& name, unsigned index, const char* type) {
    f["scan_elements/in_" + name + "_en"] = "1\n";
    f["scan_elements/in_" + name + "_index"] = std::to_string(index) + "\n";
    f["scan_elements/in_" + name + "_type"] = std::string(type) + "\n";
}

std::int64_t quantise(double value, const iio::IioChannel& ch) {
    const std::int64_t hi = ch.type.is_signed ? (std::int64_t{1} << (ch.type.real_bits - 1)) - 1
                                              : (std::int64_t{1} << ch.type.real_bits) - 1;
    const std::int64_t lo = ch.type.is_signed ? -hi - 1 : 0;
    const double counts = std::round(value / ch.scale - ch.offset);
    if (!(counts > static_cast<double>(lo))) return lo;  // also NaN
    if (counts >= static_cast<double>(hi)) return hi;
    return static_cast<std::int64_t>(counts);
}

std::uint64_t write_file(const std::filesystem::path& p, const void* data, std::size_t size) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) throw std::runtime_error(p.string() + ": cannot write");
    return size;
}

std::uint64_t write_text(const std::filesystem::path& p, const std::string& text) {
    return write_file(p, text.data(), text.size());
}

// One row per read(): scans_per_read scans, returned read_latency after the last one's stamp.
std::string reads_csv(const ImuSpec& spec, const ImuTrace& trace, std::size_t scan_bytes, std::uint64_t& reads) {
    std::string csv = std::string(iio::kIioReadsHeader) + "\n";
    const auto per = static_cast<std::size_t>(std::max(1, spec.scans_per_read));
    const auto latency_ns = static_cast<std::int64_t>(std::llround(spec.read_latency_ms * 1e6));
    for (std::size_t first = 0; first < trace.samples.size(); first += per) {
        const std::size_t n = std::min(per, trace.samples.size() - first);
        const iio::IioRead r{trace.samples[first + n - 1].t_stamp_ns + latency_ns, n * scan_bytes};
        csv += iio::format_iio_read(r) + "\n";
        ++reads;
    }
    return csv;
}

}  // namespace

double bmi160_accel_scale(int range_g) { return micro_scale(kAccelScales, range_g, "accel_range_g") * 1e-6; }
double bmi160_gyro_scale(int range_dps) { return micro_scale(kGyroScales, range_dps, "gyro_range_dps") * 1e-6; }

iio::IioFiles bmi160_description(const ImuSpec& spec) {
    iio::IioFiles f;
    f["name"] = "bmi160\n";
    f["current_timestamp_clock"] = "monotonic\n";  // the recorder selects it; the default is realtime
    f["in_accel_scale"] = int_plus_micro(micro_scale(kAccelScales, spec.accel_range_g, "accel_range_g"));
    f["in_anglvel_scale"] = int_plus_micro(micro_scale(kGyroScales, spec.gyro_range_dps, "gyro_range_dps"));
    const std::string odr = int_plus_micro(std::llround(spec.rate_hz * 1e6));
    f["in_accel_sampling_frequency"] = odr;
    f["in_anglvel_sampling_frequency"] = odr;
    // Scan indices follow the bmi160 DATA registers: magnetometer 0-3 (not enabled), gyro, accel.
    const char* axes[] = {"x", "y", "z"};
    for (unsigned i = 0; i < 3; ++i) {
        add_channel(f, std::string("anglvel_") + axes[i], 4 + i, "le:s16/16>>0");
        add_channel(f, std::string("accel_") + axes[i], 7 + i, "le:s16/16>>0");
    }
    add_channel(f, "timestamp", 10, "le:s64/64>>0");
    return f;
}

std::vector<std::uint8_t> encode_scans(const iio::IioLayout& layout, const ImuTrace& trace) {
    std::vector<std::uint8_t> out(trace.samples.size() * layout.scan_bytes, 0);
    for (std::size_t k = 0; k < trace.samples.size(); ++k) {
        const auto& s = trace.samples[k];
        const std::span<std::uint8_t> scan(out.data() + k * layout.scan_bytes, layout.scan_bytes);
        for (const auto& ch : layout.channels) {
            const auto axis = static_cast<std::size_t>(ch.axis < 0 ? 0 : ch.axis);
            if (ch.kind == iio::ChannelKind::Timestamp) {
                iio::put_raw_value(ch, s.t_stamp_ns, scan);
            } else if (ch.kind == iio::ChannelKind::Accel) {
                iio::put_raw_value(ch, quantise(s.accel_mps2[axis], ch), scan);
            } else if (ch.kind == iio::ChannelKind::AnglVel) {
                iio::put_raw_value(ch, quantise(s.gyro_radps[axis], ch), scan);
            }
        }
    }
    return out;
}

IioWritten write_iio_dir(const std::filesystem::path& iio_dir, const ImuSpec& spec, const ImuTrace& trace) {
    const auto files = bmi160_description(spec);
    auto parsed = iio::parse_iio_layout(files);  // the same reader replay uses: layout and files agree
    if (!parsed.layout) throw std::logic_error("bmi160 description does not parse: " + parsed.error);
    std::filesystem::create_directories(iio_dir / "scan_elements");
    std::filesystem::create_directories(iio_dir / "buffer");
    IioWritten w;
    for (const auto& [name, text] : files) w.bytes += write_text(iio_dir / name, text);
    w.bytes += write_text(iio_dir / "buffer" / "enable", "1\n");
    w.bytes += write_text(iio_dir / "buffer" / "watermark", std::to_string(std::max(1, spec.scans_per_read)) + "\n");
    const auto scans = encode_scans(*parsed.layout, trace);
    w.bytes += write_file(iio_dir / iio::kIioBufferFile, scans.data(), scans.size());
    w.bytes += write_text(iio_dir / iio::kIioReadsFile, reads_csv(spec, trace, parsed.layout->scan_bytes, w.reads));
    w.scans = trace.samples.size();
    return w;
}

std::uint64_t write_steps_csv(const std::filesystem::path& file, const ImuTrace& trace, std::int64_t utc_start_ns) {
    std::string csv = "t_ns,t_mono_ns,step,length_m,east_m,north_m\n";
    char buf[160];
    for (const auto& e : trace.steps) {
        std::snprintf(buf, sizeof buf, "%lld,%lld,%llu,%.4f,%.3f,%.3f\n",
                      static_cast<long long>(utc_start_ns + e.t_true_ns), static_cast<long long>(e.t_mono_ns),
                      static_cast<unsigned long long>(e.index), e.length_m, e.position_m.x(), e.position_m.y());
        csv += buf;
    }
    return write_text(file, csv);
}

}  // namespace seampos::sim
