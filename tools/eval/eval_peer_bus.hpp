// The peer link inside one process: the evaluator's engines (one per device of
// a recording) hear each other as the daemon's UDP link will make real devices
// hear each other. Messages are queued on publish and handed out by deliver(),
// so no engine is re-entered while it is still handling its own measurement.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "engine/core/peer.hpp"

namespace seampos::eval {

class InProcessPeerBus {
public:
    // Connects one engine: returns the link it publishes on (valid while the bus lives).
    engine::PeerLink& attach(engine::PeerReceiver& receiver);
    // Hands every queued message, in publish order, to every receiver but its sender.
    // Returns the number of messages delivered (one per receiver reached).
    std::size_t deliver();
    std::uint64_t published() const { return published_; }
    std::uint64_t delivered() const { return delivered_; }

private:
    class Endpoint final : public engine::PeerLink {
    public:
        Endpoint(InProcessPeerBus& bus, std::size_t index) : bus_(bus), index_(index) {}
        void publish(const engine::PeerMessage& message) override;

    private:
        InProcessPeerBus& bus_;
        std::size_t index_;
    };
    struct Queued {
        std::size_t from = 0;
        engine::PeerMessage message;
    };
    std::vector<std::unique_ptr<Endpoint>> endpoints_;
    std::vector<engine::PeerReceiver*> receivers_;
    std::deque<Queued> queue_;
    std::uint64_t published_ = 0;
    std::uint64_t delivered_ = 0;
};

}  // namespace seampos::eval
