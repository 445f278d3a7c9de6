#include "drivers/common/reopening_source.hpp"

namespace seampos::drivers {

std::optional<hal::MonoTime> ReopeningSource::wake_at() const {
    if (!is_open()) return reconnect_.retry_at();
    return open_wake_at();
}

void ReopeningSource::on_wake(hal::MonoTime now) {
    if (!is_open()) {
        if (reconnect_.retry_due(now)) try_open(now);
        return;
    }
    on_open_wake(now);
}

void ReopeningSource::try_open(hal::MonoTime now) {
    OpenResult result = open_device(now);
    if (!result.opened) {
        close_device();
        // Lost once per outage, not once per retry.
        if (reconnect_.on_failure(now)) {
            sink_.on_measurement(hal::SourceEvent{name(), now, hal::SourceEvent::Kind::Lost, std::move(result.text)});
        }
        return;
    }
    sink_.on_measurement(hal::SourceEvent{name(), now, reconnect_.on_success(), std::move(result.text)});
    on_opened(now);
}

void ReopeningSource::lose(hal::MonoTime now, const std::string& why) {
    close_device();
    reconnect_.on_lost(now);
    sink_.on_measurement(hal::SourceEvent{name(), now, hal::SourceEvent::Kind::Lost, why});
}

}  // namespace seampos::drivers
