% General manipulation robot domain, fine resolution: a refinement of coarse.lp.
% Places are refined into fine locations (components of an area), things into
% parts; coarse fluents are derived through bridge axioms.
%
% Input:   robot/1, part_of/2 (part, thing; a thing without parts is its own part),
%          graspable/1 (parts the gripper may hold), location/1, in_area/2 (location,
%          coarse place), next_to_f/2 (either direction), near_to/2 (near location,
%          location), non_placement/1, assembly_only/1 (entered only by task actions
%          while holding), may_rest/2 (part, location where it may be put down).
%          Fluents: loc_f(O,L), in_hand_f(R,X).
%          start/1 and goal/1: the coarse states before and after the transition.
% Output:  coarse(F,t): the coarse projection (loc, in_hand).
% Actions: move_f(R,L), move_local(R,L), pick_up_f(R,X), putdown_f(R,X).
% Hooks:   fixed/2 (thing cannot be picked up), carried_blocked/2 (cannot move).

#program base.
#defined fixed/2.
#defined carried_blocked/2.
#defined start/1.
#defined near_to/2.
#defined non_placement/1.
#defined assembly_only/1.
adjacent_f(L1,L2) :- next_to_f(L1,L2).
adjacent_f(L2,L1) :- next_to_f(L1,L2).

#program state(t).
holding_f(R,t) :- holds(in_hand_f(R,X),t).
carrying(R,T,t) :- holds(in_hand_f(R,X),t), part_of(X,T).
coarse(loc(O,A),t) :- holds(loc_f(O,L),t), in_area(L,A).
coarse(in_hand(R,T),t) :- carrying(R,T,t).
satisfied(F,t) :- goal(F), coarse(F,t).
% every state on the way projects onto the coarse start or end state
:- coarse(F,t), not start(F), not goal(F).

#program step(t).
possible(move_f(R,L2),t) :- robot(R), holds(loc_f(R,L1),t-1), adjacent_f(L1,L2), not carried_blocked(R,t-1).
:- occurs(move_f(R,L),t), holding_f(R,t-1), assembly_only(L).
add(loc_f(R,L),t) :- occurs(move_f(R,L),t).
add(loc_f(T,L),t) :- occurs(move_f(R,L),t), carrying(R,T,t-1).

possible(move_local(R,L),t) :- robot(R), holds(loc_f(R,N),t-1), near_to(N,L), not carried_blocked(R,t-1).
add(loc_f(R,L),t) :- occurs(move_local(R,L),t).
add(loc_f(T,L),t) :- occurs(move_local(R,L),t), carrying(R,T,t-1).

del(loc_f(O,L1),t) :- add(loc_f(O,L2),t), holds(loc_f(O,L1),t-1), L1 != L2.

possible(pick_up_f(R,X),t) :- robot(R), graspable(X), part_of(X,T), holds(loc_f(R,L),t-1),
                              holds(loc_f(T,L),t-1), not holding_f(R,t-1), not fixed(T,t-1).
add(in_hand_f(R,X),t) :- occurs(pick_up_f(R,X),t).

possible(putdown_f(R,X),t) :- holds(in_hand_f(R,X),t-1), holds(loc_f(R,L),t-1),
                              not non_placement(L), may_rest(X,L).
del(in_hand_f(R,X),t) :- occurs(putdown_f(R,X),t).

#program check(t).
:- query(t), coarse(F,t), not goal(F).
