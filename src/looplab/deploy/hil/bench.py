"""Host and virtual rig in one process on a virtual clock: deterministic HIL runs.

The two cores run exactly as over a serial port in real time (deadlines, watchdogs,
latency of ``latency`` s plus 10 bits per byte at ``baud``), but time is simulated:
the driver jumps from one event to the next (a rig tick, a frame arriving, a host
deadline). A seed gives one run, whatever the machine's load: the fault tests use it.
"""

from __future__ import annotations

from .host import HostCore
from .transport import FaultPlan, FaultyTransport, VirtualClock, VirtualEnd
from .virtual_rig import RigCore


def run_in_process(
    host: HostCore,
    rig: RigCore,
    to_rig: FaultPlan | None = None,
    to_host: FaultPlan | None = None,
    latency: float = 5e-4,
    baud: float = 115200.0,
    max_time: float | None = None,
):
    """Run ``host`` against ``rig``; ``to_rig`` faults host -> rig frames, ``to_host`` the
    others. Returns ``(HilResult, rig, (host_side, rig_side) transports)``."""
    clock = VirtualClock()
    a, b = VirtualEnd.pair(clock, latency, baud)
    ht = FaultyTransport(a, to_rig, clock) if to_rig else a
    rt = FaultyTransport(b, to_host, clock) if to_host else b
    limit = max_time if max_time is not None else host.n * host.ts + 30.0
    for f in host.hello(clock()):
        ht.write(f)
    while not host.done:
        times = [rig.next_tick_time(), host.next_deadline(), a.next_due(), b.next_due()]
        for t in (ht, rt):
            if isinstance(t, FaultyTransport):
                times.append(t.next_due())
        times = [t for t in times if t is not None]
        if not times:
            break
        clock.t = max(clock.t, min(times))
        if clock.t > limit:
            host.disconnect(clock.t, "in-process run exceeded its time limit")
            break
        now = clock.t
        for f in rig.receive(rt.read(0.0), now):
            rt.write(f)
        data = ht.read(0.0)
        for f in host.receive(data, now) if data else []:
            ht.write(f)
        nt = rig.next_tick_time()
        if nt is not None and now >= nt - 1e-12:
            for f in rig.tick(now):
                rt.write(f)
        for f in host.poll(now):
            ht.write(f)
    return host.result(), rig, (ht, rt)
