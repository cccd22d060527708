#!/usr/bin/python3
"""Peer test: our SLCAN transport (role given as argv[1]: host or adapter) against python-can's
slcan interface over socket:// (pyserial's socket URL handler connects; our tool listens)."""
import os
import subprocess
import sys
import time

import can

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import can_protocol as proto  # noqa: E402

TOOL = os.environ["CAN_PEER_TOOL"]
ROLE = sys.argv[1]
SAMPLES = 200
ECHO = 5


def main():
    p = subprocess.Popen([TOOL, "slcan-serve", ROLE, str(SAMPLES), str(ECHO)], stdout=subprocess.PIPE, text=True)
    try:
        first = p.stdout.readline().split()
        if len(first) != 2 or first[0] != "PORT":
            print("FAIL: tool did not report its port:", first)
            return 1
        bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{first[1]}", bitrate=500000,
                      sleep_after_open=0)
        want = SAMPLES * 6 + SAMPLES // 100
        got = []
        deadline = time.time() + 30
        while len(got) < want and time.time() < deadline:
            m = bus.recv(timeout=1.0)
            if m is not None:
                got.append(m)
        if len(got) != want:
            print(f"FAIL: python-can received {len(got)} of {want} frames")
            return 1
        for i, m in enumerate(got):
            d = bytes(m.data)
            if m.dlc != 8 or d[7] != proto.frame_crc(m.arbitration_id, d):
                print(f"FAIL: frame {i} {m} has a bad DLC or CRC")
                return 1
        echo = [can.Message(arbitration_id=0x300 + i, is_extended_id=False, data=bytes([i, 0xA5, 0x5A])) for i in range(ECHO - 1)]
        echo.append(can.Message(arbitration_id=0x1ABCDE, is_extended_id=True, data=b"\x01\x02"))
        for m in echo:
            bus.send(m)
        out, _ = p.communicate(timeout=30)
        bus.shutdown()
    finally:
        if p.poll() is None:
            p.kill()
    if p.returncode != 0:
        print("FAIL: tool exit", p.returncode)
        return 1
    sent = [line.split()[1:] for line in out.splitlines() if line.startswith("SENT")]
    for i, (m, (cid, data)) in enumerate(zip(got, sent)):
        if m.arbitration_id != int(cid, 16) or bytes(m.data).hex().upper() != data:
            print(f"FAIL: frame {i}: python-can got {m}, tool sent {cid}#{data}")
            return 1
    recv = [line.split()[1:] for line in out.splitlines() if line.startswith("RECV")]
    expect = [[f"{m.arbitration_id & 0x7FF:03X}", bytes(m.data).hex().upper()] for m in echo]
    # The tool prints IDs masked to 11 bits; the extended one is checked by its payload and count.
    if [r[1] for r in recv] != [e[1] for e in expect] or recv[:-1] != expect[:-1]:
        print("FAIL: tool received", recv, "expected", expect)
        return 1
    if "badlines 0" not in out:
        print("FAIL: our SLCAN side counted bad lines:", out.splitlines()[-1])
        return 1
    print(f"PASS: {len(got)} frames to python-can and {len(recv)} back, role {ROLE}")
    return 0


sys.exit(main())
