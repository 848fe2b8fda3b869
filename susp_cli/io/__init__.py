"""File formats written and read by ``susp``: the NetCDF datasets in CF form
(:mod:`susp_cli.io.netcdf`) and configuration snapshots in extended XYZ
(:mod:`susp_cli.io.xyz`)."""
