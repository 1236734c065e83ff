% Coarse robot-task beam domain (thesis 4.4): the robot domain plus assembling,
% fastening with pegs and pushing misaligned beams. Load with core/incremental.lp,
% robot/coarse.lp and beams/sequencing.lp.
%
% Input:   robot/1, beam/1, base/1, peg/1, place/1, next_to/2, distance/3 (moves
%          between places), fits_into/2,
%          fits_through/2, peg_for(P,M,F) (peg P pins male beam M to female beam F).
%          Fluents: loc/2, in_hand/2, in_assembly/1 (beams and pegs), fastened/3,
%          misaligned/1.
% Actions: assemble(R,B), fasten(R,M,F,P), push(R,B) (and the robot's).

#program base.
thing(B) :- beam(B), not base(B).
thing(P) :- peg(P).

#program state(t).
fixed(T,t) :- holds(in_assembly(T),t), not untouched(T).
move_blocked(R,t) :- holds(in_hand(R,T),t), holds(in_assembly(T),t).
% outside the assembly area things rest anywhere; inside only once assembled
putdown_blocked(R,T,t) :- holds(in_hand(R,T),t), holds(loc(R,assembly_area),t), not holds(in_assembly(T),t).
misaligned_any(t) :- holds(misaligned(B),t).

#program step(t).
possible(assemble(R,B),t) :- holds(in_hand(R,B),t-1), beam(B), holds(loc(R,assembly_area),t-1),
                             placeable(B,t-1), not misaligned_any(t-1).
add(in_assembly(B),t) :- occurs(assemble(R,B),t).
% inserting a beam knocks the other loose beams out of place
add(misaligned(B2),t) :- occurs(assemble(R,B),t), holds(in_assembly(B2),t-1), beam(B2), not base(B2).

possible(fasten(R,M,F,P),t) :- peg_for(P,M,F), holds(in_hand(R,P),t-1), holds(loc(R,assembly_area),t-1),
                               holds(in_assembly(M),t-1), holds(in_assembly(F),t-1),
                               not holds(misaligned(M),t-1), not holds(misaligned(F),t-1).
add(fastened(M,F,P),t) :- occurs(fasten(R,M,F,P),t).
add(in_assembly(P),t) :- occurs(fasten(R,M,F,P),t).
del(in_hand(R,P),t) :- occurs(fasten(R,M,F,P),t).

possible(push(R,B),t) :- robot(R), holds(misaligned(B),t-1), holds(loc(R,assembly_area),t-1), not holding(R,t-1).
del(misaligned(B),t) :- occurs(push(R,B),t).

% Sound search restrictions (they remove only plans that have an equally short
% reordering, so the shortest plan length is unchanged):
% - a misaligned beam that must be aligned again is pushed before the robot leaves
%   the assembly area empty-handed (no assembly can happen before its push, so
%   pushing earlier changes nothing else); only such beams are pushed, in name order;
% - once every beam of the goal is in, pegs are fetched in name order (their trips
%   are interchangeable).
#program state(t).
pending_beam(t) :- goal(in_assembly(B)), not holds(in_assembly(B),t).
needs_alignment(B,t) :- holds(misaligned(B),t), pending_beam(t).
needs_alignment(B,t) :- holds(misaligned(B),t), goal(fastened(B,F,P)), not holds(fastened(B,F,P),t).
needs_alignment(B,t) :- holds(misaligned(B),t), goal(fastened(M,B,P)), not holds(fastened(M,B,P),t).
open_peg(P,t) :- goal(fastened(M,F,P)), not holds(fastened(M,F,P),t), not pending_beam(t).

#program step(t).
:- occurs(move(R,P),t), holds(loc(R,assembly_area),t-1), not holding(R,t-1), needs_alignment(B,t-1).
:- occurs(push(R,B),t), not needs_alignment(B,t-1).
:- occurs(push(R,B),t), needs_alignment(B2,t-1), B2 < B.
:- occurs(pick_up(R,P2),t), open_peg(P2,t-1), open_peg(P1,t-1), P1 < P2.
% - only things the goal needs are picked up, and a thing picked up in this plan is
%   not put down before it is assembled (it was picked when it could go in, and
%   nothing can stop that while it is held: detours a shortest plan never takes);
%   a thing already in hand when planning starts may be put down.
#program base.
goal_item(B) :- goal(in_assembly(B)).
goal_item(P) :- goal(fastened(M,F,P)).
untouched(T) :- thing(T), not goal_item(T).

#program step(t).
picked(T,t) :- occurs(pick_up(R,T),t).
picked(T,t) :- picked(T,t-1).
:- occurs(putdown(R,T),t), picked(T,t-1), not holds(in_assembly(T),t-1).

% Admissible remaining-work bound checked in every state: each pending item needs
% a pick-up (unless held) and an insertion; items lying in the input area need a
% trip from there to the assembly area and, after the first, back out (items left
% elsewhere, after a failure, are only counted without trips); every inserted beam
% followed by more work is released; each beam that must be realigned now, and each
% loose beam that a pending beam's insertion will knock before its peg goes in, is
% pushed. A state that leaves more work than steps is cut at once (needs/2, see
% core/incremental.lp).
#program state(t).
pending(B,t) :- goal(in_assembly(B)), not holds(in_assembly(B),t).
pending(P,t) :- goal(fastened(M,F,P)), not holds(fastened(M,F,P),t).
held(T,t) :- holds(in_hand(R,T),t).
carried_item(t) :- pending(T,t), held(T,t).
away(t) :- pending(T,t), not held(T,t), holds(loc(T,P),t), P != input_area.
items(N,t) :- N = #count{ T : pending(T,t) }.
pending_beams(M,t) :- M = #count{ B : pending(B,t), beam(B) }.
later_push(X,t) :- pending(P,t), goal(fastened(X,F,P)), pending(F,t), holds(in_assembly(X),t), not base(X).
later_push(X,t) :- pending(P,t), goal(fastened(M,X,P)), pending(M,t), holds(in_assembly(X),t), not base(X).
pushes(K,t) :- K = #count{ now(B) : needs_alignment(B,t); later(X) : later_push(X,t) }.
releases(M,t) :- pending_beams(M,t), items(N,t), N > M.
releases(M-1,t) :- pending_beams(M,t), M > 0, items(M,t).
held_assembled(t) :- held(T,t), holds(in_assembly(T),t).
overhead(K+R+1,t) :- pushes(K,t), releases(R,t), held_assembled(t).
overhead(K+R,t) :- pushes(K,t), releases(R,t), not held_assembled(t).
needs(W,t) :- items(N,t), N > 0, carried_item(t), not away(t), overhead(O,t), robot(R), holds(loc(R,P),t),
              distance(P,assembly_area,D), W = N + (N-1) + D + 4*(N-1) + O.
needs(W,t) :- items(N,t), N > 0, not carried_item(t), not away(t), overhead(O,t), robot(R), holds(loc(R,P),t),
              distance(P,input_area,D), W = 2*N + D + 2 + 4*(N-1) + O.
needs(W,t) :- items(N,t), N > 0, away(t), overhead(O,t), W = 2*N + O.
