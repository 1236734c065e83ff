# Joinery task: RAMP easy 3, the rectangle; the same assembly as thesis domain D1 (d1.xml); 4 beams, 4 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/easy_3.yaml  (paths below are relative to this file)
assembly: ../d1.xml
beams: ../ramp_beams.xml
seed: 0
