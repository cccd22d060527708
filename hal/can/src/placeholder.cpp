// Replaced by the CAN IMU sources.
