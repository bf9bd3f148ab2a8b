"""Estimation from raw sensors: wrist F/T processing, the external wrench at the CoM."""
