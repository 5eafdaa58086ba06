"""Optimization of a swing's knots: the constraints at impact and on the path
(:mod:`.swing_constraints`), the check of a candidate swing on a fine grid
(:mod:`.swing_check`) and the solver (:mod:`.optimize`, scipy's SLSQP over the spline's
knots). Built on :mod:`..swing`, :mod:`..arm` and :mod:`..costs`.
"""
