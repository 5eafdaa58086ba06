"""Costs of a sampled swing: eq. 7's stress, eqs. 8-9's potential energy and its change and the
dynamics' numbers after them, per sample (:mod:`.metrics`), and eq. 10's costs over a whole
swing as the optimizer takes them (:mod:`.swing_costs`). Built on :mod:`..arm`.
"""
