#!/bin/sh
# Real SocketCAN: a vcan interface, our SimImu and CanImuSource on two raw sockets. Skipped (77)
# with the reason where the kernel or the permissions do not allow a vcan device.
IF=vcanNF$$
IF=$(echo "$IF" | cut -c1-15)
if ! out=$(ip link add dev "$IF" type vcan 2>&1); then
  echo "SKIP: 'ip link add dev $IF type vcan' failed: $out"
  exit 77
fi
trap 'ip link del dev "$IF" 2>/dev/null' EXIT
ip link set up "$IF" || exit 1
"$CAN_PEER_TOOL" socketcan "$IF" 2000
