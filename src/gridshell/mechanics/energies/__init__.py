"""Elastic energies of discrete elastic rods (DER), numba kernels with exact gradients and Hessians.

Modules
-------
stretching
    Axial stretching energy per edge.
bending
    Centreline bending per interior node of an isotropic, naturally straight rod
    (positions only, no twist degrees of freedom).
frames
    Reference and material frames, parallel transport and reference twist.
material_bending
    Bending through the material curvatures kappa1, kappa2 (full model with twist).
twisting
    Twisting energy per interior node (full model with twist).
spring
    Linear spring between two nodes of different rods (spring joints at crossings).
"""
