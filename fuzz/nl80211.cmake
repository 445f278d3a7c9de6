# nl80211 fuzz targets: the message decoder and the ftm.pcap record framing,
# which link libnl-3 (its attribute parser) and nothing else of the system.
seampos_fuzz_target(fuzz_nl80211 seampos_drivers_nl80211_decode)
