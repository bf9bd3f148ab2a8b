"""Simple joint-space controllers (posture holding); the whole-body QP is :mod:`cocarry.wbc`."""
