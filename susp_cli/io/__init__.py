"""File formats written and read by ``susp`` outside the NetCDF datasets
(configuration snapshots in extended XYZ)."""
