# WiFi decoder fuzz targets (included from fuzz/CMakeLists.txt); docs/wifi.md.
seampos_fuzz_target(fuzz_radiotap seampos_drivers_decode)
seampos_fuzz_target(fuzz_beacon seampos_drivers_decode)
