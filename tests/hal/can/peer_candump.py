#!/usr/bin/python3
"""Peer test: our candump logs read by python-can's can.LogReader and converted by can-utils'
log2asc (frame count and payloads match what our tool says it sent, CRCs and values check against
an independent reading of the protocol), and a log written by python-can from frames it encoded
itself decoded by our CanImuSource."""
import math
import os
import subprocess
import sys
import tempfile

import can

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import can_protocol as proto  # noqa: E402

TOOL = os.environ["CAN_PEER_TOOL"]
SAMPLES = 250


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def sent_frames(path):
    out = subprocess.run([TOOL, "write-log", path, str(SAMPLES)], check=True, capture_output=True, text=True).stdout
    frames = []
    for line in out.splitlines():
        cid, data = line.split()
        frames.append((int(cid, 16), bytes.fromhex(data)))
    return frames


def check_reader(path, frames):
    msgs = list(can.LogReader(path))
    if len(msgs) != len(frames):
        fail(f"can.LogReader read {len(msgs)} frames, tool sent {len(frames)}")
    last_t = -1.0
    for i, (m, (cid, data)) in enumerate(zip(msgs, frames)):
        if m.arbitration_id != cid or bytes(m.data) != data or m.is_extended_id or m.dlc != 8:
            fail(f"frame {i}: LogReader {m} vs sent {cid:03X}#{data.hex()}")
        if m.timestamp < last_t:
            fail(f"frame {i}: timestamps go backwards")
        last_t = m.timestamp
        if data[7] != proto.frame_crc(cid, data):
            fail(f"frame {i}: CRC {data[7]:02X} != J1850 {proto.frame_crc(cid, data):02X}")
    # Values against the tool's known pattern, within one LSB (the IMU carries its rounding residual).
    k = 0
    for cid, data in frames:
        if cid == proto.STATUS_ID:
            counter, temp, flags = proto.decode_status(data)
            if (counter + 1) % 100 != 0 or temp != 25.0 or flags != 0:
                fail(f"status frame {counter} {temp} {flags}")
            continue
        raw, counter, _ = proto.decode_data(cid, data)
        seq = k // 6
        if counter != seq:
            fail(f"frame {k}: counter {counter} != sample {seq}")
        x = float(seq)
        truth = {0x101: 1e-5 * math.sin(x), 0x102: -2e-5 * math.cos(x), 0x103: 1.7e-3,
                 0x104: 1e-3 * math.sin(0.1 * x), 0x105: 0.0, 0x106: -0.0980665}[cid]
        lsb = proto.DTHETA_LSB if cid <= 0x103 else proto.DV_LSB
        if abs(raw * lsb - truth) > lsb * 1.000001:
            fail(f"sample {seq} id {cid:03X}: {raw * lsb} vs {truth}")
        k += 1
    print(f"can.LogReader: {len(msgs)} frames match")


def check_log2asc(path, frames):
    asc = path + ".asc"
    r = subprocess.run(["log2asc", "-I", path, "-O", asc, "can0"], capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"log2asc exit {r.returncode}: {r.stderr}")
    rows = []
    with open(asc) as f:
        for line in f:
            parts = line.split()
            # "   0.010000 1  101             Rx   d 8 01 02 ..."
            if len(parts) >= 6 and parts[3] == "Rx" and parts[4] == "d":
                rows.append((int(parts[2], 16), bytes(int(b, 16) for b in parts[6:6 + int(parts[5])])))
    if rows != frames:
        fail(f"log2asc wrote {len(rows)} frames, differing from the {len(frames)} sent")
    print(f"log2asc: {len(rows)} frames match")


def check_our_decoder(tmp):
    """python-can writes frames python encoded; our decoder must recover them and count faults."""
    path = os.path.join(tmp, "python.log")
    expected = []
    rolling = {cid: 0 for cid in proto.IDS}
    with can.io.CanutilsLogWriter(path, channel="can0") as w:
        for seq in range(300):
            raws = [(seq * 7919 + 104729 * i) % 4000000 - 2000000 for i in range(6)]
            for i, cid in enumerate(sorted(proto.IDS)):
                data = bytearray(proto.encode_data(cid, raws[i], seq, rolling[cid]))
                rolling[cid] = (rolling[cid] + 1) % 16
                if seq == 40:
                    continue  # lost on the bus: a dropped sample
                if seq == 90 and i == 2:
                    data[7] ^= 0xFF  # corrupted: a CRC error, sample incomplete
                w.on_message_received(can.Message(timestamp=1700000000 + seq / 100 + i * 1e-5,
                                                  arbitration_id=cid, is_extended_id=False, data=data))
            if seq not in (40, 90):
                expected.append([seq] + raws)
    out = subprocess.run([TOOL, "decode-log", path, "100"], check=True, capture_output=True, text=True).stdout
    got = [[int(v) for v in line.split()] for line in out.splitlines() if line[0].isdigit()]
    if got != expected:
        fail(f"our decoder gave {len(got)} samples, expected {len(expected)}; first difference "
             f"{next((a, b) for a, b in zip(got, expected) if a != b) if got and expected else None}")
    integ = next(line for line in out.splitlines() if line.startswith("integrity"))
    for field in ("samples=298", "dropped=1", "incomplete=1", "crc=1", "dup=0", "ooo=0"):
        if field not in integ.split():
            fail(f"integrity line '{integ}' lacks {field}")
    print(f"our decoder: {len(got)} python-encoded samples match; {integ}")


def main():
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "imu.log")
        frames = sent_frames(path)
        if len(frames) != SAMPLES * 6 + SAMPLES // 100:
            fail(f"tool sent {len(frames)} frames")
        check_reader(path, frames)
        check_log2asc(path, frames)
        check_our_decoder(tmp)
    print("PASS")


main()
