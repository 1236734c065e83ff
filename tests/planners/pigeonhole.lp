% Test instance: twelve pigeons in eleven holes, one pigeon per hole. Unsatisfiable, and
% clasp needs far longer than any test waits to refute it (the pigeonhole principle is
% exponential for resolution), while grounding it is instant: a solve that only a
% deadline or a cancel event ends.
%
% Parts:   base (the whole problem); check(t) declares the solver's query(t).
% Input:   none.
% Output:  none (occurs/2 and final/2 stay empty).

#program base.
pigeon(1..12).
hole(1..11).
{ in(P,H) : hole(H) } = 1 :- pigeon(P).
:- in(P,H), in(Q,H), P < Q.

#program check(t).
#external query(t).
