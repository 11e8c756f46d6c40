"""Target surfaces: the paper's four shapes (eqs. 1-4) and user height fields from a formula."""
