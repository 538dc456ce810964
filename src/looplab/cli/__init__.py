"""The command line: one module per command group, derived from the registry where it can be."""
