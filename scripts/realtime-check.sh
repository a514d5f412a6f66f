#!/usr/bin/env bash
# Says whether this machine grants SCHED_FIFO to our processes (the control
# loop asks for priority 50: docs/motion.md). With CI=true, refusal is an
# error: the real-time tests' bounds assume a loop the other load cannot
# preempt (docs/dev/testing.md), so CI must not run them without it.
set -euo pipefail
if chrt -f 50 true 2>/dev/null; then
  echo "SCHED_FIFO: granted (chrt -f 50 works here)"
  exit 0
fi
why="$(chrt -f 50 true 2>&1 || true)"
echo "SCHED_FIFO: refused (${why:-chrt failed}); the control loop runs on the default scheduler"
if [ "${CI:-}" = true ]; then
  echo "CI=true needs SCHED_FIFO: run as root or give an rtprio limit (docs/dev/testing.md)" >&2
  exit 1
fi
