% Fine Tool Tidy domain: the robot domain's fine moves (robot/fine.lp) through view
% poses over the workbench, above and at each observed tool, above, approach and
% target of each pocket and the handover pose, with the task's own fine actions and
% the bridge axioms of its coarse fluents. Load with core/incremental.lp and robot/fine.lp.
%
% Input:   tool/1, own_pocket(T,Q), pocket_at(Q,L) (L: where T rests in Q), pocket_above(Q,A),
%          view(V,W) (view pose V over the workbench W), above(A,L) (the hover A over
%          the table location L of a tool), handover_at(L), bench_place/1, and the
%          robot domain's fine facts (robot, part_of, location, in_area, next_to_f).
%          Tools are not graspable/1 and may_rest/2 nowhere: the generic pick_up_f and
%          putdown_f never take one. Fluents: seen(V) (the workbench was looked at
%          from V), uncertain(T), grasped_for(T,U), stowed(T), handed(T), and the
%          robot domain's loc_f/2, in_hand_f/2.
% Output:  actions look_f(R,V), identify_f(R,T), pick_up_for_f(R,T,U), stow_f(R,T,Q),
%          hand_over_f(R,T) and the robot domain's move_f(R,L); coarse(F,t) for
%          perceived(W) (every view of W seen), uncertain, grasped_for, stowed, handed.

#program base.
#defined tool/1.
#defined own_pocket/2.
#defined pocket_at/2.
#defined above/2.
#defined graspable/1.
#defined may_rest/2.
#defined near_to/2.
#defined non_placement/1.
#defined assembly_only/1.
purpose(stow).
purpose(handover).

#program state(t).
unseen_view(W,t) :- view(V,W), not holds(seen(V),t).
coarse(perceived(W),t) :- bench_place(W), not unseen_view(W,t).
coarse(uncertain(T),t) :- holds(uncertain(T),t).
coarse(grasped_for(T,U),t) :- holds(grasped_for(T,U),t).
coarse(stowed(T),t) :- holds(stowed(T),t).
coarse(handed(T),t) :- holds(handed(T),t).
done(T,t) :- holds(stowed(T),t).
done(T,t) :- holds(handed(T),t).

#program step(t).
possible(look_f(R,V),t) :- robot(R), view(V,_), holds(loc_f(R,V),t-1), not holds(seen(V),t-1),
                           not holding_f(R,t-1).
add(seen(V),t) :- occurs(look_f(R,V),t).

possible(identify_f(R,T),t) :- robot(R), tool(T), holds(uncertain(T),t-1), holds(loc_f(T,L),t-1),
                               above(A,L), holds(loc_f(R,A),t-1), not holding_f(R,t-1).
del(uncertain(T),t) :- occurs(identify_f(R,T),t).

possible(pick_up_for_f(R,T,U),t) :- robot(R), tool(T), purpose(U), holds(loc_f(R,L),t-1), holds(loc_f(T,L),t-1),
                                    not holding_f(R,t-1), not holds(uncertain(T),t-1), not done(T,t-1).
add(in_hand_f(R,T),t) :- occurs(pick_up_for_f(R,T,U),t).
add(grasped_for(T,U),t) :- occurs(pick_up_for_f(R,T,U),t).

possible(stow_f(R,T,Q),t) :- own_pocket(T,Q), pocket_at(Q,L), holds(in_hand_f(R,T),t-1),
                             holds(grasped_for(T,stow),t-1), holds(loc_f(R,L),t-1).
del(in_hand_f(R,T),t) :- occurs(stow_f(R,T,Q),t).
del(grasped_for(T,stow),t) :- occurs(stow_f(R,T,Q),t).
add(stowed(T),t) :- occurs(stow_f(R,T,Q),t).
% the stow ends with the hand above the pocket, from where it looks in
add(loc_f(R,A),t) :- occurs(stow_f(R,T,Q),t), pocket_above(Q,A).

possible(hand_over_f(R,T),t) :- handover_at(L), tool(T), holds(in_hand_f(R,T),t-1),
                                holds(grasped_for(T,handover),t-1), holds(loc_f(R,L),t-1).
del(in_hand_f(R,T),t) :- occurs(hand_over_f(R,T),t).
del(grasped_for(T,handover),t) :- occurs(hand_over_f(R,T),t).
add(handed(T),t) :- occurs(hand_over_f(R,T),t).
