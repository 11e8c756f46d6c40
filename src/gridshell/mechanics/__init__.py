"""The rod network and its elastic models: section, network, centreline and full DER models,
spring joints, mirror symmetry; the per-element energy kernels live in :mod:`.energies`."""
