"""Book chapter 3: PID with roll-moment rejection for a pneumatic active roll control."""
