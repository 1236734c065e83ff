# Grasp planning settings (perception/grasping/planner.py).
#
# weights: Eq. 4 for the task models (contact angles P1, surface recovery P2, task P3).
# baseline: Eq. 4 without the task term: the thesis's baseline, P1 and P2 only.
# functions: per task, the task functions whose product is P3 (Eq. 7):
#   model   the task's keypoint model (tasks.yaml labels its exemplar)
#   centre  the centre preference T1 (Eq. 8)
# synthesis: perception.grasping.synthesis.SynthesisSettings.
weights: {contact: 0.3, recovery: 0.2, task: 0.5}
baseline: {contact: 0.6, recovery: 0.4, task: 0.0}
functions:
  stability: [centre]
  handover: [model, centre]
  tool_use: [model, centre]
synthesis:
  samples: 48
  rolls: 8
  sampling: task
