"""Whether a call lets the GIL go while it runs: the check run_test and compute_batch_test share.

With the interpreter never forcing a switch (a huge switch interval), the GIL changes hands only when its holder lets
it go: the probing thread does at every step of its loop (time.sleep(0)), the calling thread's Python code never
does. So the probing thread can count between the caller's two notes of the count only if the call itself lets the
GIL go; a call holding it leaves the count unchanged, however loaded the machine is.
"""

import sys
import threading
import time

NEVER_SWITCH_S = 1000.0


def counts_during(call):
    """Runs call() on another thread and returns how far this thread counted while it ran (0: it held the GIL)."""
    counts = {}
    state = {"count": 0, "done": False}

    def call_between_counts():
        counts["before"] = state["count"]
        call()
        counts["after"] = state["count"]
        state["done"] = True

    switch_interval = sys.getswitchinterval()
    sys.setswitchinterval(NEVER_SWITCH_S)
    try:
        caller = threading.Thread(target=call_between_counts)
        caller.start()
        while not state["done"]:
            state["count"] += 1
            time.sleep(0)  # lets the GIL go
        caller.join()
    finally:
        sys.setswitchinterval(switch_interval)
    return counts["after"] - counts["before"]
