# Joinery task: RAMP medium 1: two uprights closed by b9; 4 beams, 4 pegs.
# Build it in simulation: joinery run domains/beams/data/tasks/medium_1.yaml  (paths below are relative to this file)
assembly: ../medium_1.xml
beams: ../ramp_beams.xml
seed: 0
