"""The summary report: one module per section (answer, claims, health, tables, sections,
setup, relaxation, sensitivity, provenance), their formatting, and the rendering to HTML and
PDF (render, page_layout). It formats and draws; every judgement comes from sphcore.post."""
