# Tool Tidy's executive: plan with what is known, carry it out, and while the goal is not
# reached plan again with what has been observed (the first round perceives the workbench,
# the second stows and hands over what was perceived). A failed or off-plan action sends
# it round the retry (a replan), at most max_replans times (a task-file setting).
retry:
  name: Replan
  attempts: max_replans
  child:
    until_goal:
      name: Rounds
      rounds: 4
      child:
        sequence:
          name: Round
          memory: true
          children:
            - observe: {name: Observe}
            - plan: {name: Plan}
            - execute: {name: Execute}
