# Joinery task: thesis domain D2 (= RAMP medium 2): the rectangle with the diagonal b6; 5 beams, 6 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/d2.yaml  (paths below are relative to this file)
assembly: ../d2.xml
beams: ../ramp_beams.xml
seed: 0
