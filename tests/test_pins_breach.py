"""Pins (being written)."""
