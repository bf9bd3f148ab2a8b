"""Demonstrations that wire the simulation world to simple controllers."""
