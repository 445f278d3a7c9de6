#include "engine/core/output.hpp"

namespace seampos::engine {

const char* to_string(MeasurementOutcome outcome) {
    switch (outcome) {
        case MeasurementOutcome::Accepted: return "accepted";
        case MeasurementOutcome::GnssWithoutTime: return "gnss without time";
        case MeasurementOutcome::GnssWithoutPosition: return "gnss without position";
        case MeasurementOutcome::GnssWithoutTimeOrPosition: return "gnss without time or position";
        case MeasurementOutcome::PpsImplausible: return "pps edge implausible";
        case MeasurementOutcome::PpsOutOfOrder: return "pps edge out of order";
        case MeasurementOutcome::PpsDoubled: return "pps edge doubled";
        case MeasurementOutcome::PpsGated: return "pps edge gated";
        case MeasurementOutcome::PpsUnlabelled: return "pps edge unlabelled";
        case MeasurementOutcome::BeaconNotUsed: return "beacon not used";
        case MeasurementOutcome::RangeNotUsed: return "range not used";
        case MeasurementOutcome::NotConsumedYet: return "no module consumes this type yet";
    }
    return "unknown";
}

bool accepted(MeasurementOutcome outcome) {
    switch (outcome) {
        case MeasurementOutcome::Accepted:
        case MeasurementOutcome::GnssWithoutTime:
        case MeasurementOutcome::GnssWithoutPosition: return true;
        case MeasurementOutcome::GnssWithoutTimeOrPosition:
        case MeasurementOutcome::PpsImplausible:
        case MeasurementOutcome::PpsOutOfOrder:
        case MeasurementOutcome::PpsDoubled:
        case MeasurementOutcome::PpsGated:
        case MeasurementOutcome::PpsUnlabelled:
        case MeasurementOutcome::BeaconNotUsed:
        case MeasurementOutcome::RangeNotUsed:
        case MeasurementOutcome::NotConsumedYet: return false;
    }
    return false;
}

}  // namespace seampos::engine
