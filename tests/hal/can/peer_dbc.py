#!/usr/bin/python3
"""docs/nfbench-imu.dbc against the frames our simulated IMU sends: every BO_/SG_ definition is
read from the DBC text (Intel bit numbering, sign, factor) and used to decode the frames, which
must agree with the protocol document's layout (can_protocol.py). With cantools installed the DBC
is also loaded and decoded by cantools."""
import os
import re
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import can_protocol as proto  # noqa: E402

TOOL = os.environ["CAN_PEER_TOOL"]
DBC = os.environ["NF_IMU_DBC"]

BO = re.compile(r"^BO_ (\d+) (\w+): (\d+) (\w+)")
SG = re.compile(r"^ SG_ (\w+) : (\d+)\|(\d+)@([01])([+-]) \(([^,]+),([^)]+)\) \[([^|]+)\|([^\]]+)\] \"([^\"]*)\"")


def parse_dbc(path):
    messages, current = {}, None
    with open(path) as f:
        for line in f:
            m = BO.match(line)
            if m:
                current = int(m.group(1))
                messages[current] = {"name": m.group(2), "dlc": int(m.group(3)), "signals": {}}
                continue
            m = SG.match(line)
            if m and current is not None:
                name, start, length, order, sign, factor, offset = m.groups()[:7]
                if order != "1":
                    raise SystemExit(f"FAIL: {name} is not Intel byte order")
                messages[current]["signals"][name] = (int(start), int(length), sign == "-", float(factor), float(offset))
            elif line.strip() == "":
                current = None
    return messages


def extract(data, start, length, signed):
    value = int.from_bytes(data, "little") >> start & ((1 << length) - 1)
    if signed and value >> (length - 1):
        value -= 1 << length
    return value


def main():
    msgs = parse_dbc(DBC)
    if sorted(msgs) != list(range(0x101, 0x108)):
        print("FAIL: DBC messages", [hex(m) for m in sorted(msgs)])
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([TOOL, "write-log", os.path.join(tmp, "x.log"), "300"], check=True,
                             capture_output=True, text=True).stdout
    checked = 0
    for line in out.splitlines():
        cid_s, hexdata = line.split()
        cid, data = int(cid_s, 16), bytes.fromhex(hexdata)
        m = msgs[cid]
        if m["dlc"] != len(data):
            print(f"FAIL: {m['name']} DLC {m['dlc']} vs {len(data)}")
            return 1
        sig = {n: extract(data, s, l, sg) * f + o for n, (s, l, sg, f, o) in m["signals"].items()}
        if data[7] != proto.frame_crc(cid, data) or sig["Crc"] != data[7]:
            print(f"FAIL: CRC of {line}")
            return 1
        if cid == proto.STATUS_ID:
            counter, temp, flags = proto.decode_status(data)
            bits = sum(int(sig[n]) << i for i, n in enumerate(["BitGyroFault", "BitAccelFault", "BitTemperatureRange",
                                                                "BitGyroSaturated", "BitAccelSaturated",
                                                                "BitSupplyVoltage", "BitStartup"]))
            ok = sig["StatusSampleCounter"] == counter and sig["Temperature"] == temp and bits == flags
        else:
            raw, counter, rolling = proto.decode_data(cid, data)
            value_name = [n for n in m["signals"] if n not in ("SampleCounter", "RollingCounter", "Crc")][0]
            lsb = proto.DTHETA_LSB if cid <= 0x103 else proto.DV_LSB
            ok = (abs(sig[value_name] - raw * lsb) <= 1e-9 * abs(raw * lsb) and sig["SampleCounter"] == counter
                  and sig["RollingCounter"] == rolling and m["signals"][value_name][3] == lsb)
        if not ok:
            print(f"FAIL: DBC decode of {line}: {sig}")
            return 1
        checked += 1
    try:
        import cantools  # optional: not packaged in Debian 12
    except ImportError:
        cantools = None
    if cantools is not None:
        db = cantools.database.load_file(DBC)
        for line in out.splitlines()[:50]:
            cid_s, hexdata = line.split()
            db.decode_message(int(cid_s, 16), bytes.fromhex(hexdata))
    print(f"PASS: {checked} frames decode identically through the DBC"
          + ("" if cantools else " (cantools not installed: its load/decode skipped)"))
    return 0


sys.exit(main())
