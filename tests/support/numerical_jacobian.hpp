// Central-difference Jacobian of a model, for tests that check an analytic
// Jacobian against its function: column j is (f(x + h·e_j) − f(x − h·e_j)) / 2h,
// with error O(h²·f''') plus rounding O(ε·|f|/h).
#pragma once

#include <Eigen/Core>
#include <type_traits>

namespace seampos::test {

// f maps the state (x's plain type) to a double (a 1 × n row results) or to a
// vector (an m × n matrix).
template <typename F, typename Derived>
Eigen::MatrixXd numerical_jacobian(const F& f, const Eigen::MatrixBase<Derived>& x, double step) {
    using State = typename Derived::PlainObject;
    const State x0 = x;
    Eigen::MatrixXd j;
    for (Eigen::Index c = 0; c < x0.size(); ++c) {
        State hi = x0;
        State lo = x0;
        hi(c) += step;
        lo(c) -= step;
        Eigen::VectorXd column;
        if constexpr (std::is_arithmetic_v<std::decay_t<decltype(f(hi))>>) {
            column = Eigen::VectorXd::Constant(1, (f(hi) - f(lo)) / (2.0 * step));
        } else {
            column = (f(hi) - f(lo)) / (2.0 * step);
        }
        if (c == 0) j.resize(column.size(), x0.size());
        j.col(c) = column;
    }
    return j;
}

}  // namespace seampos::test
