"""Scenarios and the checks that look at models, generated code and firmware."""
