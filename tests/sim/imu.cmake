# imu simulator tests
