# Joinery task: RAMP medium 3, the rectangle with two uprights; the same assembly as thesis domain D3 (d3.xml); 6 beams, 8 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/medium_3.yaml  (paths below are relative to this file)
assembly: ../d3.xml
beams: ../ramp_beams.xml
seed: 0
