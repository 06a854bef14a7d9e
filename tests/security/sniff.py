#!/usr/bin/env python3
"""Counts what crosses the loopback interface on a DDS domain's UDP ports.

  sniff.py PORT_LO PORT_HI SECONDS MARKER...

Captures IPv4 UDP datagrams on `lo` whose source or destination port is in
[PORT_LO, PORT_HI] (a Cyclone domain D uses 7400 + 250 D and up) for SECONDS
or until SIGTERM, then prints one line: "datagrams N bytes B" followed by
"MARKER=count" for each marker (occurrences in the UDP payloads; every
datagram is seen twice on lo, outgoing and incoming). Exits 77 when the
process may not open a raw socket (needs CAP_NET_RAW).
"""
import signal
import socket
import struct
import sys
import time


def main() -> int:
    lo, hi, seconds = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    markers = [m.encode() for m in sys.argv[4:]]
    try:
        s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))  # ETH_P_ALL
        s.bind(("lo", 0))
    except (PermissionError, OSError) as e:
        print(f"SKIP: cannot capture on lo ({e}); needs root or CAP_NET_RAW", flush=True)
        return 77
    for opt in (33, socket.SO_RCVBUF):  # SO_RCVBUFFORCE (root) else what the kernel allows
        try:
            s.setsockopt(socket.SOL_SOCKET, opt, 64 << 20)
            break
        except OSError:
            pass
    s.settimeout(0.2)
    stop = False

    def on_term(*_):
        nonlocal stop
        stop = True

    signal.signal(signal.SIGTERM, on_term)
    print("capturing", flush=True)
    counts = [0] * len(markers)
    n = nbytes = 0
    end = time.time() + seconds
    while not stop and time.time() < end:
        try:
            frame = s.recv(1 << 16)
        except socket.timeout:
            continue
        if len(frame) < 14 + 20 + 8 or frame[12:14] != b"\x08\x00":  # IPv4 over lo's Ethernet header
            continue
        ip = frame[14:]
        if ip[9] != 17:  # UDP
            continue
        ihl = (ip[0] & 0x0F) * 4
        sport, dport = struct.unpack("!HH", ip[ihl:ihl + 4])
        if not (lo <= sport <= hi or lo <= dport <= hi):
            continue
        payload = ip[ihl + 8:]
        n += 1
        nbytes += len(payload)
        for i, m in enumerate(markers):
            counts[i] += payload.count(m)
    print(f"datagrams {n} bytes {nbytes} " + " ".join(f"{m.decode()}={c}" for m, c in zip(markers, counts)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
