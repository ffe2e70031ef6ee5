"""Closed forms of SPEC.md (semi-analytics and constants), SI units."""
