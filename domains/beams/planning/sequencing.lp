% Which beam may join the assembly (thesis Appendix B), shared by every layer.
%
% Input:   beam/1, base/1, fits_into(B1,B2) (an end of B1 goes into B2),
%          fits_through(M,F) (M passes through a joint of F). Fluent: in_assembly(B).
% Output:  placeable(B,t): B is not assembled, is supported and is not blocked.
%
% Beyond Appendix B: a beam is also supported by a beam it passes through, and a
% beam joined to the others only by beams passing through it (a cross piece) is
% threaded onto such a beam while that beam still has an open end.

#program base.
#defined fits_through/2.
#defined fits_into/2.
is_capped_by(B1,B2,B3) :- fits_into(B1,B2), fits_into(B1,B3), B2 != B3.
has_fit(F) :- fits_into(F,_).
has_fit(F) :- fits_into(_,F).
has_fit(F) :- fits_through(F,_).
threaded_only(F) :- fits_through(_,F), not has_fit(F).

#program state(t).
supported(B1,t) :- holds(in_assembly(B2),t), fits_into(B1,B2).
supported(B1,t) :- holds(in_assembly(B2),t), fits_into(B2,B1).
supported(M,t) :- holds(in_assembly(F),t), fits_through(M,F).
supported(F,t) :- holds(in_assembly(M),t), fits_through(M,F), threaded_only(F).
% both beams that would cap its ends are in: it can no longer be inserted
enclosed(B1,t) :- is_capped_by(B1,B2,B3), holds(in_assembly(B2),t), holds(in_assembly(B3),t).
blocked(B,t) :- enclosed(B,t).
% a beam that another passes through must come first, unless it is threaded on
blocked(F,t) :- fits_through(M,F), holds(in_assembly(M),t), not threaded_only(F).
blocked(F,t) :- fits_through(M,F), holds(in_assembly(M),t), enclosed(M,t).
% a capping beam waits for every beam it caps
blocked(B1,t) :- is_capped_by(B2,B1,B3), holds(in_assembly(B3),t), not holds(in_assembly(B2),t).
placeable(B,t) :- beam(B), not holds(in_assembly(B),t), supported(B,t), not blocked(B,t).
