// The peer link inside one process: the evaluator's engines (one per device of
// a recording) hear each other as the daemon's UDP link will make real devices
// hear each other. The caller sends each engine's EngineOutput::peer_messages
// and hands them out with deliver() once that measurement is done, so no engine
// is re-entered while it is still handling its own measurement.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "engine/core/peer.hpp"

namespace seampos::eval {

class InProcessPeerBus {
public:
    // Connects one engine: returns its endpoint, the `from` of its send() calls.
    std::size_t attach(engine::PeerReceiver& receiver);
    // Queues the messages endpoint `from` sends, in order.
    void send(std::size_t from, std::vector<engine::PeerMessage> messages);
    // Hands every queued message, in send order, to every receiver but its sender.
    // Returns the number of messages delivered (one per receiver reached).
    std::size_t deliver();
    std::uint64_t published() const { return published_; }
    std::uint64_t delivered() const { return delivered_; }

private:
    struct Queued {
        std::size_t from = 0;
        engine::PeerMessage message;
    };
    std::vector<engine::PeerReceiver*> receivers_;
    std::deque<Queued> queue_;
    std::uint64_t published_ = 0;
    std::uint64_t delivered_ = 0;
};

}  // namespace seampos::eval
