"""The particle simulation: lubrication + critical-load-model contacts under
imposed shear stress in a Lees-Edwards box (the LF-DEM method of Seto, Mari,
Morris & Denn).  Kernels are numba functions over flat numpy arrays; this
package knows nothing of sweeps, files or the CLI.
"""
