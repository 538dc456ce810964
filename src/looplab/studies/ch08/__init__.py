"""Book chapter 8: neural-network tuning of the modified PID's vibration gain (``looplab reproduce ch08``)."""
