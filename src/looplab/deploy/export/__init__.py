"""Export a looplab controller to a microcontroller board (CircuitPython, MicroPython).

:func:`generate` writes a self-contained board program whose controller functions are
the simulator's kernels; :func:`run_micropython` runs code in a real MicroPython (the
npm WebAssembly port under Node.js) for the tests.
"""

from .kernels import NotPortable, kernel_source
from .micropython import MicroPythonError, run_micropython, unavailable_reason
from .program import BoardConfig, ExportSpec, generate

__all__ = [
    "BoardConfig",
    "ExportSpec",
    "MicroPythonError",
    "NotPortable",
    "generate",
    "kernel_source",
    "run_micropython",
    "unavailable_reason",
]
