"""sphcore: the lid-driven cavity SPH solver of the initial-distribution study.

SI units inside the solver; non-dimensional (x/L, u/U) in analysis outputs. Importing the
package changes nothing in the process: the entry points apply the run-time settings with
``sphcore.runtime.configure()``.
"""

__version__ = "0.1.0"
