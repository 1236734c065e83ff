# The default executive: observe the world, plan from what is observed, execute the
# fine plan; any failed or off-plan action sends it round again (replanning), at
# most max_replans times (a task-file setting).
retry:
  name: Replan
  attempts: max_replans
  child:
    sequence:
      name: Build
      memory: true
      children:
        - observe: {name: Observe}
        - plan: {name: Plan}
        - execute: {name: Execute}
