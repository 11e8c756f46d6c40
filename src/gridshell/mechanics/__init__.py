"""The rod network and its elastic models: section, network, centreline and full DER models,
spring joints, mirror symmetry, rod presets and stresses; the per-element energy kernels live
in :mod:`.energies`."""
