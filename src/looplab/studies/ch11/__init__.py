"""Book chapter 11: the online DNN gain-scheduling PID on a pneumatic-muscle arm."""
