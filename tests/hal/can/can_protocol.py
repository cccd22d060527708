"""An independent reading of docs/can-imu-protocol.md for the peer tests: CRC-8 SAE J1850 and the
frame layouts, written from the document, not from the C++ code."""
import struct

IDS = {0x101: "dtheta_x", 0x102: "dtheta_y", 0x103: "dtheta_z", 0x104: "dv_x", 0x105: "dv_y", 0x106: "dv_z"}
STATUS_ID = 0x107
DTHETA_LSB = 1e-10
DV_LSB = 1e-9


def crc8_j1850(data: bytes) -> int:
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


assert crc8_j1850(b"123456789") == 0x4B


def frame_crc(can_id: int, data: bytes) -> int:
    return crc8_j1850(bytes([can_id >> 8, can_id & 0xFF]) + bytes(data[:7]))


def decode_data(can_id: int, data: bytes):
    """(raw int32, counter16, rolling) of a data frame."""
    raw, counter = struct.unpack_from("<iH", data, 0)
    return raw, counter, data[6] >> 4


def encode_data(can_id: int, raw: int, counter: int, rolling: int) -> bytes:
    body = struct.pack("<iHB", raw, counter & 0xFFFF, (rolling & 0xF) << 4)
    return body + bytes([frame_crc(can_id, body)])


def decode_status(data: bytes):
    counter = struct.unpack_from("<I", data, 0)[0]
    temp = data[4] | ((data[5] & 0x0F) << 8)
    if temp & 0x800:
        temp -= 0x1000
    flags = (data[5] >> 4) | ((data[6] & 0x0F) << 4)
    return counter, temp * 0.0625, flags
