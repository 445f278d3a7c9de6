# Estimation toolkit: no domain knowledge (docs/engine.md "estimation").
seampos_engine_library(seampos_engine_estimation
    allan.cpp clock_model.cpp covariance.cpp crlb.cpp geometry.cpp least_squares.cpp robust.cpp)
target_link_libraries(seampos_engine_estimation PUBLIC seampos_hal Eigen3::Eigen)
