"""The study's figures: the paper's Figures 1-5 (paper_figures), the study's own figures
(extra), shared plotting helpers (plotting) and the assembly of them all (assemble)."""
