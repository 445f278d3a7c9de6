#include "tools/eval/eval_peer_bus.hpp"

namespace seampos::eval {

engine::PeerLink& InProcessPeerBus::attach(engine::PeerReceiver& receiver) {
    endpoints_.push_back(std::make_unique<Endpoint>(*this, receivers_.size()));
    receivers_.push_back(&receiver);
    return *endpoints_.back();
}

void InProcessPeerBus::Endpoint::publish(const engine::PeerMessage& message) {
    bus_.queue_.push_back({index_, message});
    ++bus_.published_;
}

std::size_t InProcessPeerBus::deliver() {
    std::size_t n = 0;
    // A receiver may publish while handling a message; that goes to the back of
    // the queue and out in this same call, in order.
    while (!queue_.empty()) {
        const Queued q = std::move(queue_.front());
        queue_.pop_front();
        for (std::size_t i = 0; i < receivers_.size(); ++i) {
            if (i == q.from) continue;
            receivers_[i]->on_peer_message(q.message);
            ++n;
        }
    }
    delivered_ += n;
    return n;
}

}  // namespace seampos::eval
