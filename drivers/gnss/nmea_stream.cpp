#include "drivers/gnss/nmea_stream.hpp"

#include <utility>

namespace seampos::drivers::gnss {

NmeaStreamDecoder::NmeaStreamDecoder(std::string device, hal::MeasurementSink& sink,
                                     NmeaStreamOptions options)
    : device_(std::move(device)),
      sink_(sink),
      options_(std::move(options)),
      assembler_(options_.epoch) {}

void NmeaStreamDecoder::push_bytes(std::span<const char> bytes, hal::MonoTime t_rx,
                                   hal::RawTap* tap) {
    for (char c : bytes) {
        if (c != '\n') {
            if (discarding_overlong_) continue;
            if (partial_.size() >= options_.max_line_bytes) {
                // Overlong: drop what we have and everything up to the next LF.
                ++counters_.lines;
                ++counters_.dropped_overlong;
                partial_.clear();
                discarding_overlong_ = true;
                continue;
            }
            partial_.push_back(c);
            continue;
        }
        if (discarding_overlong_) {
            discarding_overlong_ = false;
            continue;
        }
        if (!partial_.empty() && partial_.back() == '\r') partial_.pop_back();
        if (tap != nullptr) tap->on_raw(device_, kNmeaStream, t_rx, partial_);
        push_line(partial_, t_rx);
        partial_.clear();
    }
}

void NmeaStreamDecoder::push_line(std::string_view line, hal::MonoTime t_rx) {
    ++counters_.lines;
    while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.remove_suffix(1);
    if (line.size() > options_.max_line_bytes) {
        ++counters_.dropped_overlong;
        return;
    }
    if (!nmea::split_line(line, pieces_)) {
        if (line.find_first_not_of(" \t") != std::string_view::npos) ++counters_.dropped_not_nmea;
        return;
    }
    for (const nmea::LinePiece& piece : pieces_) decode_piece(piece, t_rx);
    emit();
}

void NmeaStreamDecoder::decode_piece(const nmea::LinePiece& piece, hal::MonoTime t_rx) {
    using Kind = nmea::LinePiece::Kind;
    if (piece.kind == Kind::NoChecksum) {
        ++counters_.dropped_no_checksum;
        return;
    }
    if (piece.kind == Kind::BadChecksum) {
        ++counters_.dropped_bad_checksum;
        return;
    }
    nmea::DecodeResult r = nmea::decode_sentence(piece.text);
    switch (r.error) {
        case nmea::DecodeError::None:
            ++counters_.sentences_ok;
            assembler_.push(std::move(*r.sentence), t_rx, out_);
            return;
        case nmea::DecodeError::NoChecksum: ++counters_.dropped_no_checksum; return;
        case nmea::DecodeError::BadChecksum: ++counters_.dropped_bad_checksum; return;
        case nmea::DecodeError::TooLong: ++counters_.dropped_overlong; return;
        case nmea::DecodeError::Malformed: ++counters_.dropped_malformed; return;
        case nmea::DecodeError::Unsupported: ++counters_.ignored_unsupported; return;
    }
}

void NmeaStreamDecoder::emit() {
    for (hal::Measurement& m : out_) {
        if (auto* fix = std::get_if<hal::GnssFix>(&m)) {
            fix->device = device_;
            ++counters_.fixes;
        } else if (auto* sky = std::get_if<hal::GnssSky>(&m)) {
            sky->device = device_;
            ++counters_.skies;
        }
        sink_.on_measurement(m);
    }
    out_.clear();
}

void NmeaStreamDecoder::flush(hal::MonoTime now) {
    (void)now;  // t_rx of a flushed epoch stays that of its last sentence
    assembler_.flush(out_);
    emit();
}

void NmeaStreamDecoder::reset_framing() {
    partial_.clear();
    discarding_overlong_ = false;
}

hal::Counters NmeaStreamDecoder::counter_list() const {
    const NmeaStreamCounters& c = counters_;
    return {
        {"lines", c.lines, "complete lines read"},
        {"sentences_ok", c.sentences_ok, "NMEA sentences with a good checksum, decoded"},
        {"dropped_no_checksum", c.dropped_no_checksum, "sentences without a *hh checksum, dropped"},
        {"dropped_bad_checksum", c.dropped_bad_checksum, "sentences whose checksum did not match, dropped"},
        {"dropped_overlong", c.dropped_overlong, "lines longer than NMEA allows, dropped"},
        {"dropped_not_nmea", c.dropped_not_nmea, "lines that are not NMEA ($ or ! first), dropped"},
        {"dropped_malformed", c.dropped_malformed, "sentences with a good checksum but bad fields, dropped"},
        {"ignored_unsupported", c.ignored_unsupported, "well-formed sentences of a type no decoder uses"},
        {"dropped_epoch_overflow", assembler_.dropped_sentences(),
         "sentences dropped because one epoch held too many"},
        {"fixes", c.fixes, "GNSS fixes emitted"},
        {"skies", c.skies, "satellite views emitted"},
    };
}

}  // namespace seampos::drivers::gnss
