#include "engine/estimation/least_squares.hpp"

namespace seampos::engine {

LmStages robust_stages(RobustLoss loss) {
    switch (loss) {
        case RobustLoss::None: return {{RobustLoss::None, RobustLoss::None}, 1};
        case RobustLoss::Huber: return {{RobustLoss::Huber, RobustLoss::None}, 1};
        case RobustLoss::Cauchy: return {{RobustLoss::Huber, RobustLoss::Cauchy}, 2};
    }
    return {};
}

}  // namespace seampos::engine
