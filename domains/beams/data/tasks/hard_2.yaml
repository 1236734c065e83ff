# Joinery task: RAMP hard 2: the rectangle with the diagonal b6 and b9 on it; 6 beams, 7 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/hard_2.yaml  (paths below are relative to this file)
assembly: ../hard_2.xml
beams: ../ramp_beams.xml
seed: 0
