"""The swing and its splines: swing files (:mod:`.swing_file`), the not-a-knot cubic spline
without scipy (:mod:`.cubic_spline`), the spline as a constant matrix times the knots
(:mod:`.spline_basis`), the spline trajectory (:mod:`.trajectory`) and the play schedule of a
live swing (:mod:`.sample_schedule`). Imports nothing of the arm.
"""
