"""Book chapter 2: visual PID of a redundant planar 3-RRR robot (``looplab reproduce ch02``)."""
