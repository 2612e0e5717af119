"""Benchmarks that print their figures (never asserted): one module per `paretolane bench` sub-command."""
