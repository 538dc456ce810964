"""Set-ups: a plant, a controller, a reference and a loop assembled for the engine."""
