// Replaced by the Modbus turntable sources.
