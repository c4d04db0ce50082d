"""The slew lookup table of thesis Sec. 3.2: the grid, the sweep and the fitted models."""
