"""The lid-driven cavity case: fluid layouts, wall geometry per scheme, pre-relaxation and one
case end to end (cavity.case.run_case)."""
