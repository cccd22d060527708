# Modbus turntable tests (owned with hal/modbus).
