"""Studies: one module per study of a source text."""
