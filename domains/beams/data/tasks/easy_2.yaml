# Joinery task: RAMP easy 2, the "3": b9 and the flipped b8 on the upright b4; 4 beams, 3 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/easy_2.yaml  (paths below are relative to this file)
assembly: ../easy_2.xml
beams: ../ramp_beams.xml
seed: 0
