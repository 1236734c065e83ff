# Joinery task: thesis domain D1 (thesis Table 4, = RAMP easy 3): a rectangle of 4 beams and 4 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/d1.yaml  (paths below are relative to this file)
assembly: ../d1.xml
beams: ../ramp_beams.xml
seed: 0
