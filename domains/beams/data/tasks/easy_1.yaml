# Joinery task: RAMP easy 1, the "w": three beams on the base b7; 4 beams, 3 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/easy_1.yaml  (paths below are relative to this file)
assembly: ../easy_1.xml
beams: ../ramp_beams.xml
seed: 0
