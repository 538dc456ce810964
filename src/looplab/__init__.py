"""looplab: sampled-data simulation, tuning, identification and deployment of tracking controllers."""

__version__ = "0.1.0"
