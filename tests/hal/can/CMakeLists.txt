# CAN IMU tests (owned with hal/can).
