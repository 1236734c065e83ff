% Abstract beam-assembly domain (thesis 4.3, Appendix B): the shortest sequence of
% assemble(B) that brings every beam into the assembly. Load with
% core/incremental.lp and beams/sequencing.lp.
%
% Input:   beam/1, base/1, fits_into/2, fits_through/2.
% Output:  occurs(assemble(B),t).

#program base.
init(in_assembly(B)) :- base(B).
goal(in_assembly(B)) :- beam(B).

#program step(t).
possible(assemble(B),t) :- placeable(B,t-1).
add(in_assembly(B),t) :- occurs(assemble(B),t).
