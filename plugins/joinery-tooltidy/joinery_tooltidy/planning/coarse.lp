% Coarse Tool Tidy domain: the robot domain (robot/coarse.lp) with tools that exist
% only once perceived, a second look at an uncertain one, a pick-up that carries the
% grasp's purpose, stowing into a tool's own pocket and handing over to the person.
% Load with core/incremental.lp and robot/coarse.lp.
%
% Input:   tool/1 (the observed tools), own_pocket(T,Q), bench_place/1, board_place/1,
%          handover_place/1, and the robot domain's robot/1, place/1, next_to/2.
%          Fluents: perceived(W) (the workbench W was perceived), uncertain(T) (T's
%          class needs a second look), grasped_for(T,U) (T is held for purpose U:
%          stow or handover), stowed(T), handed(T), and the robot domain's loc/2, in_hand/2.
% Output:  actions perceive(R,W), identify(R,T), pick_up_for(R,T,U), stow(R,T,Q),
%          hand_over(R,T), and the robot domain's move(R,P).
% Hooks:   defines untouched/1 (the generic pick_up never takes a tool) and
%          putdown_blocked/3 (a tool leaves the hand only by stow or hand_over) of robot/coarse.lp.

#program base.
#defined tool/1.
#defined own_pocket/2.
thing(T) :- tool(T).
untouched(T) :- tool(T).
purpose(stow).
purpose(handover).

#program state(t).
putdown_blocked(R,T,t) :- tool(T), holds(in_hand(R,T),t).
done(T,t) :- holds(stowed(T),t).
done(T,t) :- holds(handed(T),t).

#program step(t).
possible(perceive(R,W),t) :- robot(R), bench_place(W), holds(loc(R,W),t-1), not holds(perceived(W),t-1),
                             not holding(R,t-1).
add(perceived(W),t) :- occurs(perceive(R,W),t).

possible(identify(R,T),t) :- robot(R), tool(T), holds(uncertain(T),t-1), holds(loc(R,P),t-1),
                             holds(loc(T,P),t-1), not holding(R,t-1).
del(uncertain(T),t) :- occurs(identify(R,T),t).

possible(pick_up_for(R,T,U),t) :- robot(R), tool(T), purpose(U), holds(loc(R,P),t-1), holds(loc(T,P),t-1),
                                  not holding(R,t-1), not holds(uncertain(T),t-1), not done(T,t-1).
add(in_hand(R,T),t) :- occurs(pick_up_for(R,T,U),t).
add(grasped_for(T,U),t) :- occurs(pick_up_for(R,T,U),t).

possible(stow(R,T,Q),t) :- own_pocket(T,Q), holds(in_hand(R,T),t-1), holds(grasped_for(T,stow),t-1),
                           holds(loc(R,P),t-1), board_place(P).
del(in_hand(R,T),t) :- occurs(stow(R,T,Q),t).
del(grasped_for(T,stow),t) :- occurs(stow(R,T,Q),t).
add(stowed(T),t) :- occurs(stow(R,T,Q),t).

possible(hand_over(R,T),t) :- tool(T), holds(in_hand(R,T),t-1), holds(grasped_for(T,handover),t-1),
                              holds(loc(R,P),t-1), handover_place(P).
del(in_hand(R,T),t) :- occurs(hand_over(R,T),t).
del(grasped_for(T,handover),t) :- occurs(hand_over(R,T),t).
add(handed(T),t) :- occurs(hand_over(R,T),t).
