"""The study set-up: the configuration's validation and the case table (config), and the
sensitivity variants and their table (sensitivity). No Snakemake inside."""
