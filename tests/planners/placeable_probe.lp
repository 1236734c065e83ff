% Test probe: shows which beams sequencing.lp finds placeable at the queried horizon.
% Load with core/incremental.lp and beams/sequencing.lp, idle_allowed and horizon 1.
%
% Input:   what sequencing.lp reads; init/1 the in_assembly fluents of the state.
% Output:  final(placeable(B),t) for every placeable beam B.

#program check(t).
final(placeable(B),t) :- query(t), placeable(B,t).
