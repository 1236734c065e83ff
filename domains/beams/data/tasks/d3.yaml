# Joinery task: thesis domain D3 (= RAMP medium 3): the rectangle with two uprights; 6 beams, 8 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/d3.yaml  (paths below are relative to this file)
assembly: ../d3.xml
beams: ../ramp_beams.xml
seed: 0
