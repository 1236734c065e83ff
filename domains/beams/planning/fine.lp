% Fine refinement of the beam task (thesis 4.5): beams are chains of links and
% joints, the robot holds a link or a peg, assembly actions are split by joint
% type and every coarse transition has a fine implementation. Load with
% core/incremental.lp, robot/fine.lp, beams/fine_bridge.lp and beams/sequencing.lp.
%
% Input:   beam/1, base/1, peg/1, joint_of(J,B), mate(B,J,B2,J2,K) (joint J of B meets
%          joint J2 of B2, K = into | through), peg_joints(P,JM,JF), approach_of/2,
%          target_of/2, through_of/2, prerotate_of/2, needs_rotation/1,
%          fits_into/2, fits_through/2 (for sequencing).
%          Fluents: loc_f/2, in_hand_f/2, in_assembly/1, misaligned/1, fastened_f(JM,JF,P).
% Actions: assemble_f_square(R,J), assemble_f_cap(R,J), assemble_f_through(R,J),
%          assemble_f_rotate(R,J), fasten(R,JM,JF,P), push(R,B).

#program base.
#defined mate/5.
#defined peg_joints/3.
#defined through_of/2.
#defined prerotate_of/2.
#defined needs_rotation/1.
#defined approach_of/2.

#program state(t).
misaligned_any(t) :- holds(misaligned(B),t).
seat_mate(B,J,t) :- mate(B,J,B2,J2,into), holds(in_assembly(B2),t).
thread_mate(B,J,t) :- mate(B,J,B2,J2,through), holds(in_assembly(B2),t).
seats(B,N,t) :- beam(B), not base(B), N = #count{ J : seat_mate(B,J,t) }.
threaded(B,t) :- thread_mate(B,_,t).
earlier_seat(B,J,t) :- seat_mate(B,J,t), seat_mate(B,J2,t), J2 < J.
first_seat(B,J,t) :- seat_mate(B,J,t), not earlier_seat(B,J,t).
earlier_thread(B,J,t) :- thread_mate(B,J,t), thread_mate(B,J2,t), J2 < J.
first_thread(B,J,t) :- thread_mate(B,J,t), not earlier_thread(B,J,t).
% the held beam may go in now
ready(R,B,t) :- carrying(R,B,t), beam(B), placeable(B,t), not misaligned_any(t).
% seating starts at the approach location, or at the through location once passed through
seat_start(B,L,t) :- ready(R,B,t), threaded(B,t), through_of(B,L).
seat_start(B,L,t) :- ready(R,B,t), not threaded(B,t), approach_of(B,L).

#program step(t).
possible(assemble_f_through(R,J),t) :- ready(R,B,t-1), first_thread(B,J,t-1), approach_of(B,L),
                                       holds(loc_f(R,L),t-1).
possible(assemble_f_square(R,J),t) :- ready(R,B,t-1), seats(B,1,t-1), first_seat(B,J,t-1),
                                      seat_start(B,L,t-1), holds(loc_f(R,L),t-1).
possible(assemble_f_cap(R,J),t) :- ready(R,B,t-1), seats(B,N,t-1), N >= 2, first_seat(B,J,t-1),
                                   seat_start(B,L,t-1), holds(loc_f(R,L),t-1).
possible(assemble_f_rotate(R,J),t) :- ready(R,B,t-1), needs_rotation(B), first_seat(B,J,t-1),
                                      prerotate_of(B,L), holds(loc_f(R,L),t-1).

% partial insertions: passed through (more seats to go) or seated square before rotating
lands(B,L,t) :- occurs(assemble_f_through(R,J),t), joint_of(J,B), seats(B,N,t-1), N > 0, through_of(B,L).
lands(B,L,t) :- occurs(assemble_f_square(R,J),t), joint_of(J,B), needs_rotation(B), prerotate_of(B,L).
completes(B,t) :- occurs(assemble_f_through(R,J),t), joint_of(J,B), seats(B,0,t-1).
completes(B,t) :- occurs(assemble_f_square(R,J),t), joint_of(J,B), not needs_rotation(B).
completes(B,t) :- occurs(assemble_f_cap(R,J),t), joint_of(J,B).
completes(B,t) :- occurs(assemble_f_rotate(R,J),t), joint_of(J,B).
lands(B,L,t) :- completes(B,t), target_of(B,L).
add(loc_f(R,L),t) :- lands(B,L,t), robot(R).
add(loc_f(B,L),t) :- lands(B,L,t).
add(in_assembly(B),t) :- completes(B,t).
% inserting a beam knocks the other loose beams to near their targets
knocked(B2,t) :- completes(B,t), holds(in_assembly(B2),t-1), beam(B2), not base(B2).
add(misaligned(B2),t) :- knocked(B2,t).
add(loc_f(B2,N),t) :- knocked(B2,t), target_of(B2,L), near_to(N,L).

possible(fasten(R,JM,JF,P),t) :- peg_joints(P,JM,JF), holds(in_hand_f(R,P),t-1), approach_of(P,L),
                                 holds(loc_f(R,L),t-1), joint_of(JM,M), joint_of(JF,F),
                                 holds(in_assembly(M),t-1), holds(in_assembly(F),t-1),
                                 not holds(misaligned(M),t-1), not holds(misaligned(F),t-1).
add(fastened_f(JM,JF,P),t) :- occurs(fasten(R,JM,JF,P),t).
add(in_assembly(P),t) :- occurs(fasten(R,JM,JF,P),t).
del(in_hand_f(R,P),t) :- occurs(fasten(R,JM,JF,P),t).
add(loc_f(R,L),t) :- occurs(fasten(R,JM,JF,P),t), target_of(P,L).
add(loc_f(P,L),t) :- occurs(fasten(R,JM,JF,P),t), target_of(P,L).

possible(push(R,B),t) :- robot(R), holds(misaligned(B),t-1), holds(loc_f(B,L),t-1),
                         holds(loc_f(R,L),t-1), not holding_f(R,t-1).
del(misaligned(B),t) :- occurs(push(R,B),t).
add(loc_f(R,L),t) :- occurs(push(R,B),t), target_of(B,L).
add(loc_f(B,L),t) :- occurs(push(R,B),t), target_of(B,L).
