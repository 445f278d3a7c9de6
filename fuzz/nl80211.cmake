# nl80211 fuzz targets
seampos_fuzz_target(fuzz_nl80211 seampos_drivers)
