# Joinery task: RAMP medium 2, the rectangle with the diagonal b6; the same assembly as thesis domain D2 (d2.xml); 5 beams, 6 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/medium_2.yaml  (paths below are relative to this file)
assembly: ../d2.xml
beams: ../ramp_beams.xml
seed: 0
