"""Fixed-point code generation from the CasADi models (later issue)."""
