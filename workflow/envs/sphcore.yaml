# Software of every rule for `snakemake --sdm conda` (the default route is the .venv that
# `make study` creates). Conda gives Python 3.11 and Pango (the PDF report's text layout);
# pip then installs exactly requirements.lock, the versions and hashes of the .venv route.
# The jobs import the sphcore package from this repository (workflow/scripts/_repo_path.py).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pango
  - pip:
      - -r ../../requirements.lock
