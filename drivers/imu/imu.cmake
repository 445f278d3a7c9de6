# IIO inertial sensors: buffer layout and scan decoding (pure), later the device source.
