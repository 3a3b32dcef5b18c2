"""The project's file formats: HDF5 run files (runs.py: layout, atomic writes, checks,
provenance) and the ParaView sidecars that point into them (xdmf.py)."""
