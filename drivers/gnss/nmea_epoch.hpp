// placeholder: the NMEA owner defines EpochAssembler and EpochOptions here.
#pragma once
#include <chrono>
#include <optional>
namespace seampos::drivers::gnss {
struct EpochOptions { std::optional<std::chrono::year_month_day> initial_date; };
class EpochAssembler { public: explicit EpochAssembler(EpochOptions = {}) {} };
}
