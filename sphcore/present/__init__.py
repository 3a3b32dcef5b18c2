"""Presentation of the study: figures, report sections, provenance and rendering of the summary
report; ``names`` (figure names and captions) imports nothing, so the DAG can read it."""
