"""The project's file formats: HDF5 run files (runs.py: layout, atomic writes, checks,
provenance) and their ParaView views (xdmf.py)."""
