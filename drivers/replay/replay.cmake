# Recordings: the manifest and the text record files (pure, with the decoders);
# writing a recording and replaying one, which read and write pcap files through
# libpcap (wifi.pcap, ftm.pcap; common/pcap_writer.cpp).
target_sources(seampos_drivers_decode PRIVATE
    replay/recording.cpp
    replay/record_files.cpp)

add_library(seampos_drivers_replay STATIC
    common/pcap_writer.cpp
    wifi/pcap_file.cpp
    wifi/nl80211_pcap.cpp
    replay/recording_writer.cpp
    replay/replay_source.cpp)
target_link_libraries(seampos_drivers_replay
    PUBLIC seampos_drivers_decode seampos_drivers_nl80211_decode
    PRIVATE seampos_warnings spdlog::spdlog PkgConfig::LIBPCAP)
