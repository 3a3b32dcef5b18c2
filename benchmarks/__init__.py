"""The benchmarks: this machine's WCSPH ceiling, the solver's throughput and paired speed
measurements, job overheads and the limits round. Run each as ``python -m benchmarks.NAME``
from the repository root; results are written beside them (git-ignored)."""
