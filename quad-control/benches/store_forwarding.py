#!/usr/bin/env python3
"""Store-forwarding check of the flight step (quad-control/README.md, "Cost of one step").

x86-64 cores forward a load from the store buffer only if one earlier store covers it; a load
of a value stored shortly before in narrower pieces (a 16-byte copy of fields just written one
by one) waits until those stores reach the cache. This script runs a driver under
`valgrind --tool=lackey --trace-mem=yes` and lists, per instruction pair, the loads that
overlap a store executed within WINDOW instructions before but are not contained in the
youngest such store, for loads by the program's own code (valgrind loads a position-independent
program at 0x108000 and the libraries from 0x4000000 on, which are left out: so the loads
inside libm's `sincosf`, say, are not checked; `addr2line -e BINARY ADDRESS-0x108000` names the
source line).

    cargo build --release -p quad-control --example step_count
    python3 quad-control/benches/store_forwarding.py target/release/examples/step_count high_pass 800
    cc -O2 -o /tmp/step quad-control/benches/reference_step.c -lm
    python3 quad-control/benches/store_forwarding.py /tmp/step 1200

A pair of the step repeats once per step (or per height sample: every 8th in the driver).
"""
import collections
import os
import subprocess
import sys
import tempfile

WINDOW = int(os.environ.get("WINDOW", "600"))
# valgrind's first library address: the program's own code lies below.
LIBRARIES = 0x4000000


def main() -> None:
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    with tempfile.NamedTemporaryFile(suffix=".lackey") as log:
        # The program's own output is not wanted (the drivers print their time per step);
        # valgrind's complaints are, on failure.
        run = subprocess.run(
            ["valgrind", "--tool=lackey", "--trace-mem=yes", f"--log-file={log.name}"]
            + sys.argv[1:],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        if run.returncode != 0:
            sys.exit(f"valgrind failed ({run.returncode}):\n{run.stderr}")
        with open(log.name) as lines:
            hits, distances, instructions, loads = scan(lines)
    print(f"instructions {instructions}, program loads {loads}, window {WINDOW} instructions")
    for (ip, store_ip, size, store_size), n in hits.most_common(20):
        near, far = distances[(ip, store_ip, size, store_size)]
        print(
            f"load at {ip:#x} ({size} B) overlaps the store at {store_ip:#x} "
            f"({store_size} B) {near} to {far} instructions before, {n} times"
        )
    if not hits:
        print("no load waits for a narrower store")


def scan(lines):
    """Counts, per (load ip, store ip, load size, store size), the loads not covered by the
    youngest overlapping store within WINDOW instructions, with the nearest and farthest
    distance in instructions."""
    executed = 0
    ip = 0
    loads = 0
    stores = collections.deque()
    hits = collections.Counter()
    distances = {}
    for line in lines:
        if line.startswith("I  "):
            executed += 1
            ip = int(line[3:].split(",")[0], 16)
            continue
        if len(line) < 4 or line[0] != " " or line[1] not in "LSM":
            continue
        kind = line[1]
        address, size = line[3:].split(",")
        address, size = int(address, 16), int(size)
        while stores and stores[0][0] < executed - WINDOW:
            stores.popleft()
        if kind in "LM" and ip < LIBRARIES:
            loads += 1
            for when, s_address, s_size, s_ip in reversed(stores):
                if s_address < address + size and address < s_address + s_size:
                    if not (s_address <= address and address + size <= s_address + s_size):
                        key = (ip, s_ip, size, s_size)
                        hits[key] += 1
                        d = executed - when
                        near, far = distances.get(key, (d, d))
                        distances[key] = (min(near, d), max(far, d))
                    break
        if kind in "SM":
            stores.append((executed, address, size, ip))
    return hits, distances, executed, loads


if __name__ == "__main__":
    main()
