"""Identification of the testbed from rig logs: the static curve from a slow ramp
(:mod:`.static`), Theta, d, tau, t_rise from step responses (:mod:`.dynamic`), validated
CSV input (:mod:`.csvdata`) and simulator-made logs for tests (:mod:`.synthetic`)."""
