% General manipulation robot domain, coarse resolution (thesis Appendix A).
% Reusable by any task: a robot moves between adjacent places, picks up one thing
% at a time and puts it down; things in hand move with it; grasp modes change
% with an empty hand.
%
% Input:   robot/1, thing/1, place/1, next_to/2 (either direction), grasp_mode/1.
%          Fluents: loc(O,P), in_hand(R,T), grasp_mode(R,G).
% Hooks a task may define: fixed(T,t) (T cannot be picked up at t), untouched(T)
%          (T is never picked up in this problem: a static restriction the grounder
%          uses), move_blocked(R,t), putdown_blocked(R,T,t).
% Actions: move(R,P), pick_up(R,T), putdown(R,T), change_grasp_mode(R,G).

#program base.
#defined fixed/2.
#defined untouched/1.
#defined move_blocked/2.
#defined putdown_blocked/3.
#defined grasp_mode/1.
adjacent(P1,P2) :- next_to(P1,P2).
adjacent(P2,P1) :- next_to(P1,P2).

#program state(t).
holding(R,t) :- holds(in_hand(R,T),t).

#program step(t).
possible(move(R,P2),t) :- robot(R), holds(loc(R,P1),t-1), adjacent(P1,P2), not move_blocked(R,t-1).
add(loc(R,P),t) :- occurs(move(R,P),t).
add(loc(T,P),t) :- occurs(move(R,P),t), holds(in_hand(R,T),t-1).
del(loc(O,P1),t) :- add(loc(O,P2),t), holds(loc(O,P1),t-1), P1 != P2.

possible(pick_up(R,T),t) :- robot(R), thing(T), not untouched(T), holds(loc(R,P),t-1), holds(loc(T,P),t-1),
                            not holding(R,t-1), not fixed(T,t-1).
add(in_hand(R,T),t) :- occurs(pick_up(R,T),t).

possible(putdown(R,T),t) :- holds(in_hand(R,T),t-1), not putdown_blocked(R,T,t-1).
del(in_hand(R,T),t) :- occurs(putdown(R,T),t).

possible(change_grasp_mode(R,G),t) :- robot(R), grasp_mode(G), not holds(grasp_mode(R,G),t-1),
                                      not holding(R,t-1).
add(grasp_mode(R,G),t) :- occurs(change_grasp_mode(R,G),t).
del(grasp_mode(R,G0),t) :- occurs(change_grasp_mode(R,G),t), holds(grasp_mode(R,G0),t-1), G0 != G.
