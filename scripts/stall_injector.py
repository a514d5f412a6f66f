#!/usr/bin/python3
"""Stalls a CPU now and then, as a virtual machine's host does when it takes
the CPUs away (steal time, a paused vCPU): a SCHED_FIFO priority-99 process
pinned to the CPU spins for up to STALL_MS about every PERIOD_MS, so every
thread on that CPU, the real-time control loop included, stops for that
long.

    stall_injector.py CPU STALL_MS PERIOD_MS SEED

The stalls follow a schedule drawn from SEED on the monotonic clock (from
the next whole second), so injectors started with the same seed on every
CPU stall them all at once: the whole machine pauses, and no thread can
escape to another CPU. scripts/stress-test.sh --stalls starts one per CPU.
Needs root (SCHED_FIFO).
"""

import math
import os
import random
import sys
import time


def main():
    cpu, stall_ms, period_ms, seed = (int(sys.argv[1]), float(sys.argv[2]),
                                      float(sys.argv[3]), int(sys.argv[4]))
    rng = random.Random(seed)
    os.sched_setaffinity(0, {cpu})
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(99))
    t = math.ceil(time.monotonic()) + 1.0
    while True:
        t += period_ms * rng.uniform(0.5, 1.5) * 1e-3
        length = stall_ms * rng.uniform(0.5, 1.0) * 1e-3
        now = time.monotonic()
        if t > now:
            time.sleep(t - now)  # the CPU is free meanwhile
        end = t + length
        while time.monotonic() < end:
            pass


if __name__ == "__main__":
    main()
