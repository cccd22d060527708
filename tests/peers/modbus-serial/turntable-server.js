// A turntable scripted to nfbench's default register map (docs/turntable-modbus.md), served by the npm
// modbus-serial ServerTCP: a Modbus implementation written by others, so the nfbench driver's
// framing, word order and command sequence are checked against an independent peer.
// The "table" is trivial on purpose: a move jumps to its target, a run reports its rate.
// Prints "listening on 127.0.0.1:PORT", then one line per register write: "write ADDR VALUE".
"use strict";
const net = require("net");
const ModbusRTU = require("modbus-serial");

const UNIT_ID = 1;
const STATUS = { ready: 1, moving: 2, inPosition: 4, atRate: 8, fault: 16, estop: 32 };
const holding = new Array(9).fill(0);
const input = new Array(13).fill(0);

function floatFromWords(hi, lo) {
  const b = Buffer.alloc(4);
  b.writeUInt16BE(hi, 0);
  b.writeUInt16BE(lo, 2);
  return b.readFloatBE(0);
}
function putFloat(addr, value) {
  const b = Buffer.alloc(4);
  b.writeFloatBE(value, 0);
  input[addr] = b.readUInt16BE(0);
  input[addr + 1] = b.readUInt16BE(2);
}

putFloat(0, 12.5);                    // position_deg
putFloat(2, 0);                       // rate_deg_s
input[4] = STATUS.ready | STATUS.inPosition;
input[5] = 0;                         // fault_code
input[6] = 0x0012; input[7] = 0x3456; // encoder_counts = 0x00123456
input[8] = 7;                         // command_ack

function execute(command) {
  if (command === 1 && !(input[4] & STATUS.estop)) {
    putFloat(0, floatFromWords(holding[1], holding[2]));
    putFloat(2, 0);
    input[4] = STATUS.ready | STATUS.inPosition;
    input[8]++;
  } else if (command === 2 && !(input[4] & STATUS.estop)) {
    putFloat(2, floatFromWords(holding[3], holding[4]));
    input[4] = STATUS.ready | STATUS.moving | STATUS.atRate;
    input[8]++;
  } else if (command === 3) {
    putFloat(2, 0);
    input[4] = input[4] & ~(STATUS.moving | STATUS.atRate);
    input[8]++;
  } else if (command === 4) {
    putFloat(2, 0);
    input[4] = STATUS.fault | STATUS.estop;
    input[5] = 3;
    input[8]++;
  } else if (command !== 0) {
    throw { modbusErrorCode: 0x04, msg: "refused" };
  }
}

const vector = {
  getInputRegister(addr) {
    if (addr >= input.length) throw { modbusErrorCode: 0x02, msg: "illegal address" };
    return input[addr];
  },
  getHoldingRegister(addr) {
    if (addr >= holding.length) throw { modbusErrorCode: 0x02, msg: "illegal address" };
    return holding[addr];
  },
  setRegister(addr, value) {
    if (addr >= holding.length) throw { modbusErrorCode: 0x02, msg: "illegal address" };
    console.log(`write ${addr} ${value}`);
    holding[addr] = value;
    if (addr === 0) execute(value);
  },
};

// ServerTCP takes port 0 for "502", so find a free port first (tests run in parallel).
const probe = net.createServer();
probe.listen(0, "127.0.0.1", () => {
  const port = probe.address().port;
  probe.close(() => {
    const server = new ModbusRTU.ServerTCP(vector, { host: "127.0.0.1", port, unitID: UNIT_ID });
    server.on("initialized", () => console.log(`listening on 127.0.0.1:${port}`));
    server.on("socketError", () => {});
    process.on("SIGTERM", () => server.close(() => process.exit(0)));
  });
});
