#!/usr/bin/python3
"""The profile decoder's multiplexed status against canmatrix, a DBC reader we
did not write: a vendor status message multiplexed into pages (temperature on page 0, BIT flags
packed as the bits of one signal on page 1, an uptime on page 2,
tests/hal/can/data/vendor-mux-imu.dbc) and the profile that maps them with bit and mask selectors
(vendor-mux-imu.json). canmatrix encodes random pages; what our decoder reports after each frame
(through profile_peer_tool) must be what canmatrix decodes from the frames so far, read the way the
profile says: a page's signals only from that page, the last value kept, a flag set when
raw & mask != 0. The other way, the status frames our encoder sends must decode with canmatrix to
the pages and values asked for. Exits 77 (skipped) only when canmatrix cannot be imported."""
import decimal
import logging
import os
import random
import subprocess
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
logging.disable(logging.WARNING)  # canmatrix logs notes on attributes it does not map
try:
    import canmatrix.formats
except ImportError as e:
    print(f"SKIP: canmatrix is not importable ({e}); apt-get install python3-canmatrix")
    sys.exit(77)

TOOL = os.environ["PROFILE_PEER_TOOL"]
DATA = os.path.join(os.environ["NF_SOURCE_DIR"], "tests", "hal", "can", "data")
DBC = os.path.join(DATA, "vendor-mux-imu.dbc")
PROFILE = os.path.join(DATA, "vendor-mux-imu.json")
TRIALS = 600
D = decimal.Decimal
# nfbench's BIT flags (docs/can-imu-protocol.md §5.1) and the profile's selectors of BitFlags.
GYRO_FAULT, ACCEL_FAULT, STARTUP = 1 << 0, 1 << 1, 1 << 6
SELECTORS = [(GYRO_FAULT, 0x0001), (ACCEL_FAULT, 0x0006), (STARTUP, 0x8000)]


def run_tool(commands):
    out = subprocess.run([TOOL, PROFILE], input="\n".join(commands) + "\n", capture_output=True, text=True,
                         timeout=60)
    lines = out.stdout.splitlines()
    if out.returncode != 0 or len(lines) != len(commands):
        raise SystemExit(f"FAIL: profile_peer_tool: exit {out.returncode}: {out.stdout[-500:]} {out.stderr[-500:]}")
    return lines


def main():
    rng = random.Random(20261224)
    db = canmatrix.formats.loadp_flat(DBC)
    status = next(f for f in db.frames if f.name == "STATUS")
    address = f"{status.arbitration_id.id:x} {int(status.arbitration_id.extended)}"
    signal = {s.name: s for s in status.signals}

    # canmatrix encodes, we decode.
    commands, expected = [], []
    temperature, flags = None, 0
    for _ in range(TRIALS):
        page = rng.randrange(3)
        raws = {"Page": page}
        if page == 0:
            raws["Temperature"] = rng.randint(-32768, 32767)
        elif page == 1:
            raws["BitFlags"] = rng.choice([0, 0x0001, 0x0002, 0x0004, 0x0006, 0x8000, rng.randrange(65536)])
        else:
            raws["Uptime"] = rng.randrange(1 << 32)
        data = bytes(status.encode(raws))
        decoded = status.decode(data)
        if "Page" not in decoded or int(decoded["Page"].raw_value) != page:
            raise SystemExit(f"FAIL: canmatrix decodes page {decoded.get('Page')} from {data.hex()}, encoded {page}")
        if "Temperature" in decoded:
            temperature = float(decoded["Temperature"].phys_value)
        if "BitFlags" in decoded:
            raw = int(decoded["BitFlags"].raw_value)
            flags = sum(flag for flag, mask in SELECTORS if raw & mask)
        commands.append(f"push {address} {data.hex()}")
        # Until the first status frame the decoder has none; after it, the fields not yet on any
        # page read as the report's defaults (0 degC, no flags).
        expected.append((0.0 if temperature is None else temperature, flags))
    checked = 0
    for command, line, (want_t, want_f) in zip(commands, run_tool(commands), expected):
        fields = dict(item.split("=", 1) for item in line.split())
        got_t, got_f = float(fields["temperature"]), int(fields["flags"])
        if abs(got_t - want_t) > 1e-9 or got_f != want_f:
            raise SystemExit(f"FAIL: after {command}: ours {line}, canmatrix temperature={want_t!r} flags={want_f}")
        checked += 1

    # We encode, canmatrix decodes: the encoder sends the profile's pages (0 and 1) in turn.
    commands, asked = [], []
    for _ in range(200):
        t = float(D(rng.randint(-32768, 32767)) * D("0.01"))
        f = sum(flag for flag, _ in SELECTORS if rng.random() < 0.5)
        commands.append(f"status {t!r} {f}")
        asked.append((t, f))
    pages = []
    for (t, f), line in zip(asked, run_tool(commands)):
        ident, hex_data = line.split()
        if int(ident, 16) != status.arbitration_id.id:
            raise SystemExit(f"FAIL: our status frame has id {ident}")
        decoded = status.decode(bytes.fromhex(hex_data))
        page = int(decoded["Page"].raw_value)
        pages.append(page)
        present = {s.name for s in status.signals if s.mux_val is None or s.mux_val == page}
        if set(decoded) != present:
            raise SystemExit(f"FAIL: canmatrix decodes {sorted(decoded)} from our page {page} {hex_data}")
        if page == 0 and abs(float(decoded["Temperature"].phys_value) - t) > 1e-9:
            raise SystemExit(f"FAIL: our page 0 {hex_data} for {t!r} degC reads {decoded['Temperature'].phys_value}")
        if page == 1:
            raw = int(decoded["BitFlags"].raw_value)
            got = sum(flag for flag, mask in SELECTORS if raw & mask)
            if got != f:
                raise SystemExit(f"FAIL: our page 1 {hex_data} for flags {f} reads BitFlags {raw:#06x}")
        checked += 1
    if sorted(set(pages)) != [0, 1] or any(a == b for a, b in zip(pages, pages[1:])):
        raise SystemExit(f"FAIL: our encoder's pages are not 0 and 1 in turn: {pages[:10]}")
    print(f"PASS: {checked} status frames agree with canmatrix ({signal['Page'].name} pages 0-2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
