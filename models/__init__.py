"""Symbolic models of the device (SYSTEM.md section 4), the design file and the plant."""
