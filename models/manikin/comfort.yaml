# Comfort and maximum ranges of the manikin's head joint, in degrees, for the head agent and
# the comfort report. Positive flexion looks down; lateral tilt and axial rotation are
# symmetric. Sources: README.md.
head_flexion:   {comfort: [0, 25], maximum: [-45, 50]}   # ISO 11226 head inclination 0–25°
head_lateral:   {comfort: [-10, 10], maximum: [-40, 40]} # ISO 11226 lateral tilt ±10°
head_rotation:  {comfort: [-45, 45], maximum: [-80, 80]} # no ISO class; half the maximum
