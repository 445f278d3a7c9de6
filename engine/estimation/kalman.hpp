// One Kalman predict and one gated update, on fixed-size Eigen types, for
// every filter in the engine (the device clock mapper, each AP's clock sync,
// the AP tracker, UNILS's EKF to come).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace seampos::engine {

// P ↦ F·P·Fᵀ + Q (the state's own transition is the caller's: it may be
// written without F, or re-anchor integer parts).
template <int N>
Eigen::Matrix<double, N, N> kalman_predict_covariance(const Eigen::Matrix<double, N, N>& p,
                                                      const Eigen::Matrix<double, N, N>& f,
                                                      const Eigen::Matrix<double, N, N>& q) {
    return f * p * f.transpose() + q;
}

// The linear predict x ↦ F·x with the covariance above.
template <int N>
void kalman_predict(Eigen::Matrix<double, N, 1>& x, Eigen::Matrix<double, N, N>& p,
                    const Eigen::Matrix<double, N, N>& f, const Eigen::Matrix<double, N, N>& q) {
    x = f * x;
    p = kalman_predict_covariance<N>(p, f, q);
}

// An update's outcome: the normalised innovation squared yᵀS⁻¹y, and whether
// the gate rejected it (the state is then unchanged).
struct KalmanGate {
    bool rejected = false;
    double chi2 = 0.0;
};

namespace kalman_detail {

// S⁻¹·v as Eigen's LDLT solves it: for a 1 × 1 S a division (0 where |S| is
// at or below the smallest normal double, LDLT's pseudo-inverse), without the
// row swaps on which GCC 12 reports false -Warray-bounds.
template <int M, typename V>
V solve_s(const Eigen::Matrix<double, M, M>& s, const V& v) {
    if constexpr (M == 1) {
        if (std::abs(s(0, 0)) > std::numeric_limits<double>::min()) return v / s(0, 0);
        return V::Zero(v.rows(), v.cols());
    } else {
        return s.ldlt().solve(v);
    }
}

}  // namespace kalman_detail

// Gated update with innovation y = z − h(x) and measurement covariance R. The
// Joseph form (I−KH)P(I−KH)ᵀ + KRKᵀ stays positive semi-definite when R is
// tiny against P, and P is made exactly symmetric again (evaluated apart from
// P: written in place, the lower half would be averaged with the new upper).
// A NaN χ² is rejected.
template <int N, int M>
KalmanGate kalman_update(Eigen::Matrix<double, N, 1>& x, Eigen::Matrix<double, N, N>& p,
                         const Eigen::Matrix<double, M, N>& h, const Eigen::Matrix<double, M, 1>& y,
                         const Eigen::Matrix<double, M, M>& r, double gate_chi2) {
    const Eigen::Matrix<double, M, M> s = h * p * h.transpose() + r;
    const double chi2 = y.dot(kalman_detail::solve_s<M>(s, y));
    if (!(chi2 <= gate_chi2)) return {true, chi2};
    const Eigen::Matrix<double, M, N> kt = kalman_detail::solve_s<M>(s, Eigen::Matrix<double, M, N>(h * p));
    const Eigen::Matrix<double, N, M> k = kt.transpose();
    const Eigen::Matrix<double, N, N> i_kh = Eigen::Matrix<double, N, N>::Identity() - k * h;
    x += k * y;
    const Eigen::Matrix<double, N, N> joseph = i_kh * p * i_kh.transpose() + k * r * k.transpose();
    p = 0.5 * (joseph + joseph.transpose());
    return {false, chi2};
}

// The same for one scalar measurement (h a row, variance r).
template <int N>
KalmanGate kalman_update(Eigen::Matrix<double, N, 1>& x, Eigen::Matrix<double, N, N>& p,
                         const Eigen::Matrix<double, 1, N>& h, double innovation, double r, double gate_chi2) {
    return kalman_update<N, 1>(x, p, h, Eigen::Matrix<double, 1, 1>(innovation), Eigen::Matrix<double, 1, 1>(r),
                               gate_chi2);
}

}  // namespace seampos::engine
