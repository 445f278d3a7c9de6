// Which timing error model a simulation uses.
#pragma once

#include <cstdint>

namespace seampos::sim {

// thesis: the paper's idealised timing (ns beacon transmit times, Bluetooth hop
// timing); realistic: what shipping hardware gives (docs/simulator.md, sources cited).
enum class ErrorModel : std::uint8_t { Thesis, Realistic };
const char* to_string(ErrorModel m);

}  // namespace seampos::sim
