% Bridge axioms of the beam task's fine refinement, and what assembled things
% forbid the robot. Enough on its own for transitions that only move, pick up or
% put down (zooming leaves out the assembly actions, which cannot occur in them).
% Load with core/incremental.lp and robot/fine.lp.
%
% Input:   joint_of(J,B). Fluents: in_assembly/1, misaligned/1, fastened_f(JM,JF,P).
% Output:  coarse(F,t) for in_assembly, misaligned and fastened.

#program base.
#defined joint_of/2.
#defined fastened_f/3.

#program state(t).
fixed(T,t) :- holds(in_assembly(T),t).
carried_blocked(R,t) :- carrying(R,T,t), holds(in_assembly(T),t).
coarse(in_assembly(T),t) :- holds(in_assembly(T),t).
coarse(misaligned(B),t) :- holds(misaligned(B),t).
coarse(fastened(M,F,P),t) :- holds(fastened_f(JM,JF,P),t), joint_of(JM,M), joint_of(JF,F).
