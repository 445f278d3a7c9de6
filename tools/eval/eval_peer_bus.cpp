#include "tools/eval/eval_peer_bus.hpp"

#include <utility>

namespace seampos::eval {

std::size_t InProcessPeerBus::attach(engine::PeerReceiver& receiver) {
    receivers_.push_back(&receiver);
    return receivers_.size() - 1;
}

void InProcessPeerBus::send(std::size_t from, std::vector<engine::PeerMessage> messages) {
    for (auto& m : messages) {
        queue_.push_back({from, std::move(m)});
        ++published_;
    }
}

std::size_t InProcessPeerBus::deliver() {
    std::size_t n = 0;
    // A receiver's reply (sent while handling a message) goes to the back of the
    // queue and out in this same call, in order.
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
