# Estimation toolkit: no domain knowledge (docs/engine.md "estimation").
seampos_engine_library(seampos_engine_estimation allan.cpp clock_model.cpp crlb.cpp)
target_link_libraries(seampos_engine_estimation PUBLIC seampos_hal Eigen3::Eigen)
