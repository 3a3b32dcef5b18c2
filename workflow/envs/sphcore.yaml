# Software of every rule for `snakemake --use-conda` (the default route is the .venv that
# `make study` creates; this file mirrors its pins in pyproject.toml). The jobs import the
# sphcore package from this repository (workflow/scripts/_repo_path.py appends the checkout to
# sys.path).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - numpy=2.4
  - numba=0.68
  - h5py=3.16
  - pandas=3.1
  - matplotlib-base=3.11
  - scipy=1.17
  - scikit-fem=12.0
  - pyyaml=6.0
  - jsonschema=4.26
  - jinja2=3.1
  - weasyprint=70
