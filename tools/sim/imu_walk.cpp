#include "tools/sim/imu_walk.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tools/sim/core_random.hpp"

namespace seampos::sim {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;

double wrap_pi(double a) { return std::remainder(a, 2.0 * kPi); }

// State carried from sample to sample while walking one device's track.
class Walker {
public:
    Walker(const ImuTruthInput& truth, const ImuSpec& spec, std::uint64_t seed, std::size_t device)
        : truth_(truth), spec_(spec), clock_(make_rng(seed, "imu.clock", device)),
          bias_(make_rng(seed, "imu.bias", device)), noise_(make_rng(seed, "imu.noise", device)),
          steps_(make_rng(seed, "imu.steps", device)) {}

    ImuTrace run();

private:
    double draw_step_length() {
        return std::max(0.2 * spec_.step_length_m, spec_.step_length_m + spec_.step_length_sd_m * standard_normal(steps_));
    }
    void draw_biases();
    void advance_steps(std::int64_t t_ns, const Eigen::Vector2d& p_m, const Eigen::Vector2d& delta_m,
                       std::int64_t dt_ns);
    double turn_rate(const DeviceState& st, double dt_s);
    ImuSimSample sample(std::int64_t t_ns, const DeviceState& st, double rate_radps);
    void add_errors(ImuSimSample& s, double dt_s);
    std::int64_t stamp(std::int64_t t_ns);

    const ImuTruthInput& truth_;
    const ImuSpec& spec_;
    Rng clock_, bias_, noise_, steps_;
    ImuTrace trace_;
    double walked_m_ = 0.0;      // distance since the start
    double step_start_m_ = 0.0;  // distance at which the current step began
    double step_length_m_ = 0.0;
    double yaw_rad_ = 0.0;       // the body's (and phone's) heading, following the truth's
    bool started_ = false;
    std::array<double, 3> gyro_walk_radps_{};
    std::int64_t last_stamp_ns_ = 0;
};

void Walker::draw_biases() {
    for (std::size_t i = 0; i < 3; ++i) {
        trace_.accel_bias_mps2[i] = spec_.accel_bias_sd_mg * 1e-3 * kStandardGravity_mps2 * standard_normal(bias_);
    }
    for (std::size_t i = 0; i < 3; ++i) trace_.gyro_bias_radps[i] = spec_.gyro_bias_sd_dps * kDegToRad * standard_normal(bias_);
}

// Completes every step whose length the walked distance has passed during this sample
// interval; the event time is interpolated along the interval (constant speed within it).
void Walker::advance_steps(std::int64_t t_ns, const Eigen::Vector2d& p_m, const Eigen::Vector2d& delta_m,
                           std::int64_t dt_ns) {
    const double ds_m = delta_m.norm();
    walked_m_ += ds_m;
    while (walked_m_ - step_start_m_ >= step_length_m_) {
        const double over_m = walked_m_ - step_start_m_ - step_length_m_;
        const double back = ds_m > 0.0 ? std::clamp(over_m / ds_m, 0.0, 1.0) : 0.0;
        StepEvent e;
        e.t_true_ns = t_ns - static_cast<std::int64_t>(std::llround(back * static_cast<double>(dt_ns)));
        e.t_mono_ns = truth_.mono_ns(e.t_true_ns);
        e.index = trace_.steps.size() + 1;
        e.length_m = step_length_m_;
        e.position_m = p_m - back * delta_m;
        trace_.steps.push_back(e);
        step_start_m_ += step_length_m_;
        step_length_m_ = draw_step_length();
    }
}

// The body turns towards the truth's heading at most max_turn_rate, so an instant
// corner in the World becomes a quick, physical turn the gyroscope can measure.
double Walker::turn_rate(const DeviceState& st, double dt_s) {
    if (!started_) {
        yaw_rad_ = st.heading_rad;
        return 0.0;
    }
    const double max_rate = spec_.max_turn_rate_dps * kDegToRad;
    const double rate = std::clamp(wrap_pi(st.heading_rad - yaw_rad_) / dt_s, -max_rate, max_rate);
    yaw_rad_ = wrap_pi(yaw_rad_ + rate * dt_s);
    return rate;
}

// Device frame: x right, y forward, z up (phone flat, screen up, top pointing along
// the body's heading); an accelerometer at rest reads +g on z.
ImuSimSample Walker::sample(std::int64_t t_ns, const DeviceState& st, double rate_radps) {
    ImuSimSample s;
    s.t_true_ns = t_ns;
    s.true_accel_mps2 = {0.0, 0.0, kStandardGravity_mps2};
    s.true_gyro_radps = {0.0, 0.0, rate_radps};
    const double speed_mps = st.velocity_mps.norm();
    if (st.walking && speed_mps > 0.0) {
        const double frac = (walked_m_ - step_start_m_) / step_length_m_;  // 0..1 through this step
        const double stride = static_cast<double>(trace_.steps.size() % 2) + frac;  // 0..2 through a stride
        s.true_accel_mps2[2] += spec_.vertical_peak_mps2 * std::sin(2.0 * kPi * frac);
        s.true_accel_mps2[1] += spec_.forward_peak_mps2 * std::cos(2.0 * kPi * frac);
        // Sway at half the step rate, and the centripetal pull towards the turn (left is -x).
        s.true_accel_mps2[0] += spec_.lateral_peak_mps2 * std::sin(kPi * stride) - speed_mps * rate_radps;
    }
    return s;
}

void Walker::add_errors(ImuSimSample& s, double dt_s) {
    const double sa = accel_noise_sigma_mps2(spec_);
    const double sg = gyro_noise_sigma_radps(spec_);
    for (std::size_t i = 0; i < 3; ++i) {
        s.accel_mps2[i] = s.true_accel_mps2[i] + trace_.accel_bias_mps2[i] + sa * standard_normal(noise_);
    }
    for (std::size_t i = 0; i < 3; ++i) {
        s.gyro_radps[i] = s.true_gyro_radps[i] + trace_.gyro_bias_radps[i] + gyro_walk_radps_[i] + sg * standard_normal(noise_);
        gyro_walk_radps_[i] += spec_.gyro_bias_walk_dps_rts * kDegToRad * std::sqrt(dt_s) * standard_normal(noise_);
    }
}

// The driver stamps each scan in its interrupt handler: the device clock at the true
// sample time plus a latency that is never negative; stamps strictly increase.
std::int64_t Walker::stamp(std::int64_t t_ns) {
    const double latency_ns = std::abs(standard_normal(clock_)) * spec_.timestamp_jitter_us * 1e3;
    std::int64_t ts = truth_.mono_ns(t_ns) + static_cast<std::int64_t>(std::llround(latency_ns));
    if (started_ && ts <= last_stamp_ns_) ts = last_stamp_ns_ + 1;
    last_stamp_ns_ = ts;
    return ts;
}

ImuTrace Walker::run() {
    const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / spec_.rate_hz));
    const double dt_s = static_cast<double>(period_ns) * 1e-9;
    draw_biases();
    step_length_m_ = draw_step_length();
    const auto first_ns = static_cast<std::int64_t>(uniform01(clock_) * static_cast<double>(period_ns));
    Eigen::Vector2d prev_m = truth_.state(first_ns).position_m.head<2>();
    trace_.samples.reserve(static_cast<std::size_t>(std::max<std::int64_t>(0, truth_.duration_ns / period_ns + 1)));
    for (std::int64_t t = first_ns; t <= truth_.duration_ns; t += period_ns) {
        const DeviceState st = truth_.state(t);
        const Eigen::Vector2d p_m = st.position_m.head<2>();
        advance_steps(t, p_m, p_m - prev_m, period_ns);
        prev_m = p_m;
        const double rate = turn_rate(st, dt_s);
        ImuSimSample s = sample(t, st, rate);
        add_errors(s, dt_s);
        s.t_stamp_ns = stamp(t);
        started_ = true;
        trace_.samples.push_back(s);
    }
    trace_.distance_m = walked_m_;
    return std::move(trace_);
}

}  // namespace

double accel_noise_sigma_mps2(const ImuSpec& spec) {
    return spec.accel_noise_ug_rthz * 1e-6 * kStandardGravity_mps2 * std::sqrt(spec.rate_hz / 2.0);
}

double gyro_noise_sigma_radps(const ImuSpec& spec) {
    return spec.gyro_noise_dps_rthz * kDegToRad * std::sqrt(spec.rate_hz / 2.0);
}

ImuTrace simulate_walk(const ImuTruthInput& truth, const ImuSpec& spec, std::uint64_t seed, std::size_t device) {
    Walker w(truth, spec, seed, device);
    return w.run();
}

}  // namespace seampos::sim
