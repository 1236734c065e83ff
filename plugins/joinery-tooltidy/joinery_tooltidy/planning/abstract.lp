% Abstract Tool Tidy domain: which tool to stow or hand over next, after perceiving
% the workbench once. Load with core/incremental.lp.
%
% Input:   bench_place(W) (the workbench), stow_goal(T) and handover_goal(T) (the
%          observed tools the task file's classes were matched to), unseen(C) (a
%          class the task asks for that no observed tool has). Goals: goal/1 facts.
%          Fluents: perceived(W), stowed(T), handed(T).
% Output:  occurs(perceive(W),t), occurs(stow(T),t), occurs(hand_over(T),t).

#program base.
#defined stow_goal/1.
#defined handover_goal/1.
#defined unseen/1.
% a goal naming a class the workbench was not seen to hold has no plan
:- unseen(C).

#program state(t).
explored(t) :- bench_place(W), holds(perceived(W),t).

#program step(t).
possible(perceive(W),t) :- bench_place(W), not holds(perceived(W),t-1).
add(perceived(W),t) :- occurs(perceive(W),t).
possible(stow(T),t) :- stow_goal(T), explored(t-1), not holds(stowed(T),t-1).
add(stowed(T),t) :- occurs(stow(T),t).
possible(hand_over(T),t) :- handover_goal(T), explored(t-1), not holds(handed(T),t-1).
add(handed(T),t) :- occurs(hand_over(T),t).
