# Joinery task: thesis domain D4 (= RAMP hard 1 without b9): three uprights; 7 beams, 10 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/d4.yaml  (paths below are relative to this file)
assembly: ../d4.xml
beams: ../ramp_beams.xml
seed: 0
