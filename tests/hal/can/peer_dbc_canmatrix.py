#!/usr/bin/python3
"""Our DBC reader (nf::can_dbc, through dbc_peer_tool) against canmatrix, a DBC reader we did not
write, on every DBC the repository ships: both must see the same messages and signals; frames that
canmatrix encodes from random physical values must decode with our reader to canmatrix's physical
values; frames that our reader encodes must decode with canmatrix to the values asked for
(rounded to the signal's raw grid). Exits 77 (skipped) only when canmatrix cannot be imported."""
import decimal
import glob
import logging
import os
import random
import struct
import subprocess
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
logging.disable(logging.WARNING)  # canmatrix logs notes on attributes it does not map
try:
    import canmatrix.formats
except ImportError as e:
    print(f"SKIP: canmatrix is not importable ({e}); apt-get install python3-canmatrix")
    sys.exit(77)

TOOL = os.environ["DBC_PEER_TOOL"]
SOURCE = os.environ["NF_SOURCE_DIR"]
DBCS = [os.path.join(SOURCE, "docs", "nfbench-imu.dbc")] + sorted(
    glob.glob(os.path.join(SOURCE, "examples", "imu-profiles", "*.dbc")))
TRIALS = 300
D = decimal.Decimal


def run_tool(path, commands):
    out = subprocess.run([TOOL, path], input="\n".join(commands) + "\n", capture_output=True, text=True,
                         timeout=60)
    lines = out.stdout.splitlines()
    if out.returncode != 0 or len(lines) < len(commands):
        raise SystemExit(f"FAIL: dbc_peer_tool {path}: exit {out.returncode}: {out.stdout[-500:]} {out.stderr[-500:]}")
    return lines


def parse_values(line):
    return {} if line == "-" else {k: float(v) for k, v in (item.split("=", 1) for item in line.split())}


def present(frame, mux_value):
    return [s for s in frame.signals if s.mux_val is None or s.mux_val == mux_value]


def random_physical(signal, rng):
    """A physical value in the signal's stated range, or (a quarter of the time, or when the DBC
    gives no range) anywhere in its raw range."""
    lo, hi = float(signal.min), float(signal.max)
    if signal.is_float:
        return rng.uniform(lo, hi) if lo < hi else rng.uniform(-1e6, 1e6)
    if lo >= hi or rng.random() < 0.25:
        raw_lo, raw_hi = signal.calculate_raw_range()
        raw = rng.randint(int(raw_lo), int(raw_hi))
        return float(D(raw) * signal.factor + signal.offset)
    return rng.uniform(lo, hi)


def raw_for(signal, physical):
    """canmatrix's raw value for `physical` (its phys2raw truncates toward zero), kept in range."""
    raw = signal.phys2raw(D(repr(physical)))
    if signal.is_float:
        return float(raw)
    raw_lo, raw_hi = signal.calculate_raw_range()
    return max(int(raw_lo), min(int(raw_hi), int(raw)))


def expected_raw(signal, physical):
    """Rounded to nearest, halves away from zero, saturated: what our encoder promises. Returns
    (raw, is_near_tie) so that a value within 1e-9 LSB of a half may round either way."""
    exact = (D(repr(physical)) - signal.offset) / signal.factor
    rounded = int(exact.to_integral_value(rounding=decimal.ROUND_HALF_UP))
    near_tie = abs(abs(exact - int(exact)) - D("0.5")) < D("1e-9")
    raw_lo, raw_hi = signal.calculate_raw_range()
    return max(int(raw_lo), min(int(raw_hi), rounded)), near_tie


def close(ours, theirs, signal):
    if signal.is_float:
        return abs(ours - theirs) <= 1e-12 * max(1.0, abs(theirs))
    # Far below one LSB, so that a raw value off by one cannot pass.
    return abs(ours - theirs) <= 1e-6 * abs(float(signal.factor)) + 1e-12 * abs(theirs)


def check_structure(path, db):
    ours = run_tool(path, ["describe"])
    theirs = []
    for f in db.frames:
        sigs = []
        for s in f.signals:
            sigs.append(s.name + ("/M" if s.is_multiplexer else f"/m{s.mux_val}" if s.mux_val is not None else ""))
        theirs.append(f"M {f.arbitration_id.id:x} {int(f.arbitration_id.extended)} {f.size} {f.name} " + " ".join(sigs))
    if sorted(ours) != sorted(theirs):
        raise SystemExit(f"FAIL: {path}: structure differs:\n ours   {sorted(ours)}\n theirs {sorted(theirs)}")
    return len(theirs)


def check_file(path, rng):
    db = canmatrix.formats.loadp_flat(path)
    if db is None or not db.frames:
        raise SystemExit(f"FAIL: canmatrix read no frames from {path}")
    frames = check_structure(path, db)
    forward, reverse, cases = [], [], []
    for f in db.frames:
        mux_values = sorted({s.mux_val for s in f.signals if s.mux_val is not None}) or [None]
        address = f"{f.arbitration_id.id:x} {int(f.arbitration_id.extended)}"
        for trial in range(TRIALS):
            mux_value = mux_values[trial % len(mux_values)]
            signals = present(f, mux_value)
            physical = {}
            for s in signals:
                physical[s.name] = float(mux_value) if s.is_multiplexer else random_physical(s, rng)
            # canmatrix encodes, we decode.
            raws = {s.name: (mux_value if s.is_multiplexer else raw_for(s, physical[s.name])) for s in signals}
            data = bytes(f.encode(raws))
            if len(data) != f.size:
                raise SystemExit(f"FAIL: canmatrix encoded {len(data)} bytes for {f.name}")
            theirs = {name: (float(d.phys_value), d.signal) for name, d in f.decode(data).items()}
            forward.append(f"decode {address} {data.hex()}")
            # We encode, canmatrix decodes.
            reverse.append(f"encode {address} " + " ".join(f"{n}={v!r}" for n, v in physical.items()))
            cases.append((f, signals, physical, theirs, data))
    ours_forward = run_tool(path, forward)
    ours_reverse = run_tool(path, reverse)
    checked = 0
    for (f, signals, physical, theirs, data), dec_line, enc_line in zip(cases, ours_forward, ours_reverse):
        ours = parse_values(dec_line)
        if set(ours) != set(theirs):
            raise SystemExit(f"FAIL: {f.name} {data.hex()}: we decode {sorted(ours)}, canmatrix {sorted(theirs)}")
        for name, (value, signal) in theirs.items():
            if not close(ours[name], value, signal):
                raise SystemExit(f"FAIL: {path} {f.name}.{name} of {data.hex()}: ours {ours[name]!r}, "
                                 f"canmatrix {value!r}")
            checked += 1
        our_data = bytes.fromhex(enc_line)
        if len(our_data) != f.size:
            raise SystemExit(f"FAIL: we encoded {len(our_data)} bytes for {f.name}: {enc_line}")
        decoded = f.decode(our_data)
        if set(decoded) != {s.name for s in signals}:
            raise SystemExit(f"FAIL: canmatrix decodes {sorted(decoded)} from our {f.name} {enc_line}")
        for s in signals:
            got = decoded[s.name]
            if s.is_float:
                fmt = "<f" if s.size == 32 else "<d"
                want = struct.unpack(fmt, struct.pack(fmt, float((D(repr(physical[s.name])) - s.offset) / s.factor)))[0]
                ok = abs(float(got.raw_value) - want) <= 1e-15 * max(1.0, abs(want))
            else:
                want, near_tie = expected_raw(s, physical[s.name])
                ok = got.raw_value == want or (near_tie and abs(got.raw_value - want) == 1)
            if not ok:
                raise SystemExit(f"FAIL: {path} {f.name}.{s.name}: we encoded {physical[s.name]!r} as {enc_line}, "
                                 f"canmatrix reads raw {got.raw_value!r}, expected {want!r}")
            checked += 1
    print(f"{os.path.relpath(path, SOURCE)}: {frames} messages, {len(cases)} frames each way, "
          f"{checked} signal values agree with canmatrix")
    return checked


def main():
    rng = random.Random(20240611)
    total = sum(check_file(path, rng) for path in DBCS)
    print(f"PASS: {len(DBCS)} DBC files, {total} signal values")
    return 0


if __name__ == "__main__":
    sys.exit(main())
