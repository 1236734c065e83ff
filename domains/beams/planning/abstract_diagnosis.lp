% Diagnosis for an assembly with no valid sequence: place as many beams as possible
% in the available steps (load with abstract.lp, idle_allowed and query false).
%
% Input:   diagnose(t) external, true for the last step.
% Output:  final(F,t) of an optimal model; the beams missing from it cannot be placed.

#program check(t).
#external diagnose(t).
final(F,t) :- diagnose(t), holds(F,t).
:~ diagnose(t), beam(B), not holds(in_assembly(B),t). [1@1,B]
