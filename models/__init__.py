"""Symbolic models of the device (docs/device.md 4), the design file and the plant."""
