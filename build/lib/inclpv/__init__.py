"""inclpv."""
