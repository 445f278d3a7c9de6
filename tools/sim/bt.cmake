# Bluetooth simulator (bt.btsnoop): HCI encoders + btsnoop, error models, piconet/SMSR schedule.
target_sources(seampos_sim PRIVATE bt_sim.cpp bt_spec.cpp bt_hci.cpp bt_errors.cpp bt_piconet.cpp)
