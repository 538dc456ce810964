"""Hardware in the loop over a serial link.

``protocol``: the frames (``docs/hil-protocol.md``); ``transport``: serial, pty and
in-process links and the fault-injecting wrapper; ``virtual_rig``: the simulated
testbed as a device; ``host``: looplab's controller against a port; ``bench``: both in
one process on a virtual clock (deterministic tests).
"""

from .host import HilResult, HostCore, run_serial
from .transport import FaultPlan, FaultyTransport, LinkDown, SerialTransport
from .virtual_rig import RigCore, serve_pty

__all__ = [
    "FaultPlan",
    "FaultyTransport",
    "HilResult",
    "HostCore",
    "LinkDown",
    "RigCore",
    "SerialTransport",
    "run_serial",
    "serve_pty",
]
