% Incremental planning frame shared by every layer (multi-shot, one action per step).
%
% Parts:   base, state(t) (derived facts about the state at t, grounded from t=0),
%          step(t) (action choice and effects from t-1 to t), check(t) (goal at t).
% Input:   init/1 inertial fluents true at 0; goal/1 fluents required at the horizon;
%          idle_allowed/0 lets a step pass without an action (diagnosis only);
%          step_index/1 the steps that may end a plan (0..upper bound); the solver
%          switches the external within(S) on for every S up to the current horizon.
% Domain:  possible(A,t) candidate actions, add(F,t) / del(F,t) effects,
%          satisfied(F,t) for goal fluents that are derived rather than held, constraints,
%          needs(W,t): at least W more actions are needed after step t (an
%          admissible bound; a state whose bound passes the horizon is cut).
% Output:  occurs(A,t) the plan (t = 1..horizon); final(F,t) the state at the queried horizon t.

#program base.
#defined idle_allowed/0.
#defined del/2.
#defined needs/2.
#external within(S) : step_index(S).
holds(F,0) :- init(F).

#program state(t).
satisfied(F,t) :- goal(F), holds(F,t).
:- needs(W,t), not within(t+W).

#program step(t).
{ occurs(A,t) : possible(A,t) } 1.
acted(t) :- occurs(A,t).
:- not acted(t), not idle_allowed.
holds(F,t) :- add(F,t).
holds(F,t) :- holds(F,t-1), not del(F,t).

#program check(t).
#external query(t).
:- query(t), goal(F), not satisfied(F,t).
final(F,t) :- query(t), holds(F,t).

#show occurs/2.
#show final/2.
