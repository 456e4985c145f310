#!/usr/bin/python3
"""Expected MPI efficiency of a study at many ranks (docs/cluster.md, issue 12).

A discrete-event simulation of the scheme in apps/cli/mpi_executor.cpp: rank 0 hands out guided
chunks (at most CAP items, about remaining / (2 P), at least 1), at most 3 per worker at a time,
one more per returned chunk; between messages it computes one item itself. Each message costs
rank 0 a fixed overhead plus the measured per-row cost for every row it receives, and takes a
one-way latency to arrive. Item costs are the measured per-point costs of the study, in index
order (a larger study repeats them).

  build/bench/point_costs bench/scaling_study.toml /tmp/costs.csv
  /usr/bin/python3 scripts/bench/cluster_model.py /tmp/costs.csv

Prints, for 2, 16, 64 and 256 ranks (one thread each) and chunk caps 1 to 64, the efficiency
T1 / (P T_P) and rank 0's busy fraction for messages and rows. The message overhead and latency
are assumptions (options), not measurements: intra-node shared memory is about 1 us, a cluster
network 2 to 20 us.
"""
import argparse
import heapq


def read_costs(path):
    costs, writer = [], None
    with open(path) as f:
        next(f)
        for line in f:
            if line.startswith("# writer_seconds_per_row,"):
                writer = float(line.split(",")[1])
            elif line.strip():
                costs.append(float(line.split(",")[1]))
    return costs, writer


def simulate(costs, n_items, ranks, cap, c_row, c_msg, latency, depth=3):
    """Wall time of n_items over `ranks` ranks; returns (time, rank 0's message/row busy time)."""
    item = lambda i: costs[i % len(costs)]
    nxt = 0
    events = []  # (time, kind, worker, first, n) kind 0: a result arrives at rank 0
    worker_free = [0.0] * ranks  # when each worker finishes its queued chunks
    busy_msgs = 0.0

    def size():
        share = -(-(n_items - nxt) // (2 * ranks))
        return min(n_items - nxt, max(1, min(cap, share)))

    def hand_out(w, now):
        nonlocal nxt
        if nxt >= n_items:
            return
        n = size()
        first = nxt
        nxt += n
        start = max(now + latency, worker_free[w])
        work = sum(item(i) for i in range(first, first + n))
        worker_free[w] = start + work
        heapq.heappush(events, (worker_free[w] + latency, w, n))

    t = 0.0
    for w in range(1, ranks):
        for _ in range(depth):
            hand_out(w, t)
            t += c_msg
            busy_msgs += c_msg
    outstanding = len(events)
    while nxt < n_items or events:
        # Messages that have arrived by now are handled first.
        while events and events[0][0] <= t:
            _, w, n = heapq.heappop(events)
            cost = c_msg + n * c_row
            t += cost
            busy_msgs += cost
            hand_out(w, t)
        if nxt < n_items:  # one item of its own
            t += item(nxt)
            nxt += 1
        elif events:
            t = max(t, events[0][0])
    del outstanding
    return t, busy_msgs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("costs")
    ap.add_argument("--message-overhead-us", type=float, default=5.0)
    ap.add_argument("--latency-us", type=float, default=10.0)
    ap.add_argument("--scale", type=int, default=64, help="the larger study: this many times the points")
    a = ap.parse_args()
    costs, c_row = read_costs(a.costs)
    c_msg, lat = a.message_overhead_us * 1e-6, a.latency_us * 1e-6
    mean = sum(costs) / len(costs)
    print(f"{len(costs)} points, mean {mean * 1e3:.3g} ms; writer {c_row * 1e6:.3g} us per row; "
          f"assumed message overhead {a.message_overhead_us:g} us, latency {a.latency_us:g} us")
    for n_items in (len(costs), a.scale * len(costs)):
        t1 = sum(costs) * n_items / len(costs)
        print(f"\n{n_items} points (one rank: {t1:.3g} s)")
        print("| ranks | " + " | ".join(f"cap {c}" for c in (1, 4, 16, 64)) + " |")
        print("|---|" + "---|" * 4)
        for ranks in (2, 16, 64, 256):
            cells = []
            for cap in (1, 4, 16, 64):
                tp, busy = simulate(costs, n_items, ranks, cap, c_row, c_msg, lat)
                cells.append(f"{t1 / (ranks * tp):.2f} (rank 0 {100 * busy / tp:.0f} %)")
            print(f"| {ranks} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
