"""A Zenoh peer that tries to join a split run's TLS tunnel and send it a goal.

Usage: intruder.py ENDPOINT SECONDS [--ca FILE] [--cert FILE --key FILE]

It connects to ENDPOINT (tls/... or tcp/...) as a peer (scouting off), with the CA it trusts
and the client certificate it shows, if any; for SECONDS it publishes a goal-sized message on
the tunnel's channel keys and looks for the tunnel's offers. Prints one JSON line: the peers it
was linked to and the offers it saw (both stay empty when the tunnel refuses it).
"""

import argparse
import json
import struct
import time

import zenoh


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("endpoint")
    ap.add_argument("seconds", type=float)
    ap.add_argument("--ca")
    ap.add_argument("--cert")
    ap.add_argument("--key")
    args = ap.parse_args()

    conf = zenoh.Config()
    settings = {
        "mode": "peer",
        "connect/endpoints": [args.endpoint],
        "listen/endpoints": [],
        "scouting/multicast/enabled": False,
        "scouting/gossip/enabled": False,
        "connect/exit_on_failure": False,
        "connect/timeout_ms": -1,
    }
    if args.ca:
        settings["transport/link/tls/root_ca_certificate"] = args.ca
    if args.cert:
        settings["transport/link/tls/connect_certificate"] = args.cert
        settings["transport/link/tls/connect_private_key"] = args.key
        # Zenoh shows a client certificate only with mTLS on
        settings["transport/link/tls/enable_mtls"] = True
    for key, value in settings.items():
        conf.insert_json5(key, json.dumps(value))

    session = zenoh.open(conf)
    # a goal at (1, 1): the message the contract would carry, on the keys the tunnel's
    # channels use
    goal = struct.pack("<ddd", 1.0, 1.0, 0.0) + bytes(8)
    peers, offers, puts = set(), set(), 0
    deadline = time.monotonic() + args.seconds
    while time.monotonic() < deadline:
        for zid in session.info.peers_zid():
            peers.add(str(zid))
        for reply in session.liveliness().get("iox2/v1/offer/**", timeout=0.3):
            if reply.ok is not None:
                offers.add(str(reply.ok.key_expr))
        session.put("iox2/v1/channel/goal", goal)
        puts += 1
        time.sleep(0.2)
    session.close()
    print(json.dumps({"peers": sorted(peers), "offers": sorted(offers), "puts": puts}))


if __name__ == "__main__":
    main()
