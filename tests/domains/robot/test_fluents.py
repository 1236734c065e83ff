"""The robot domain's fluent constructors, tests, queries and updates."""

from __future__ import annotations

from joinery.domains.robot.fluents import (
    coarse_robot_fluent,
    grasp_mode,
    held_part,
    held_thing,
    held_things,
    in_hand,
    in_hand_f,
    is_in_hand,
    is_in_hand_f,
    is_loc,
    is_loc_f,
    loc,
    loc_f,
    location_of,
    locations,
    moved,
    moved_f,
    place_of,
    things_at,
)

COARSE = frozenset({loc("r", "p1"), loc("t", "p1"), in_hand("r", "t"), loc("u", "p2")})
FINE = frozenset({loc_f("r", "a1"), loc_f("t", "a1"), in_hand_f("r", "t_link"), loc_f("u", "b2")})


def test_constructors_spell_the_asp_atoms():
    assert loc("r", "p1") == ("loc", "r", "p1")
    assert in_hand("r", "t") == ("in_hand", "r", "t")
    assert grasp_mode("r", "pinch") == ("grasp_mode", "r", "pinch")
    assert loc_f("r", "a1") == ("loc_f", "r", "a1")
    assert in_hand_f("r", "t_link") == ("in_hand_f", "r", "t_link")


def test_tests_recognise_only_their_predicate():
    assert is_loc(loc("r", "p")) and not is_loc(loc_f("r", "p")) and not is_loc(in_hand("r", "p"))
    assert is_loc_f(loc_f("r", "l")) and not is_loc_f(loc("r", "l"))
    assert is_in_hand(in_hand("r", "t")) and not is_in_hand(in_hand_f("r", "t"))
    assert is_in_hand_f(in_hand_f("r", "x")) and not is_in_hand_f(("in_hand_f", "r"))


def test_coarse_queries():
    assert place_of(COARSE, "t") == "p1" and place_of(COARSE, "nothing") is None
    assert held_thing(COARSE, "r") == "t" and held_thing(COARSE, "other") is None
    assert held_things(COARSE) == {"t"}


def test_fine_queries():
    assert location_of(FINE, "u") == "b2" and location_of(FINE, "nothing") is None
    assert held_part(FINE, "r") == "t_link" and held_part(FINE - {in_hand_f("r", "t_link")}, "r") is None
    assert things_at(FINE, "a1") == {"r", "t"} and things_at(FINE, "nowhere") == set()
    assert locations(FINE) == {("r", "a1"), ("t", "a1"), ("u", "b2")}
    assert held_thing(FINE, "r") is None and place_of(FINE, "r") is None  # the resolutions do not mix


def test_moves_replace_only_the_things_own_location():
    assert moved(COARSE, "r", "p2") == set(COARSE - {loc("r", "p1")} | {loc("r", "p2")})
    assert moved_f(FINE, "t", "c3") == set(FINE - {loc_f("t", "a1")} | {loc_f("t", "c3")})
    assert moved_f(FINE, "new", "c3") == set(FINE | {loc_f("new", "c3")})


def test_coarse_projection_of_robot_fluents():
    def area(location: str) -> str:
        return {"a1": "area_a", "b2": "area_b"}[location]

    def thing(part: str) -> str:
        return part.removesuffix("_link")

    assert coarse_robot_fluent(loc_f("r", "a1"), area, thing) == loc("r", "area_a")
    assert coarse_robot_fluent(in_hand_f("r", "t_link"), area, thing) == in_hand("r", "t")
    assert coarse_robot_fluent(("in_assembly", "t"), area, thing) is None
