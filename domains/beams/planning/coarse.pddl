; Coarse robot-task beam domain (thesis 4.4) in PDDL: the dynamics of robot/coarse.lp,
; beams/sequencing.lp and beams/coarse.lp (without their search restrictions and
; remaining-work bound, which are search helpers, not dynamics). Written for outside
; planners (Fast Downward); domains/beams/pddl.py writes the matching problem files.
;
; Objects: robot, place, beam and peg (beams and pegs are items).
; Static facts: base/1, fits_into/2, fits_through/2, peg_for(P,M,F) as in the ASP
;   instance, and what the ASP programs derive from it in their base part:
;   adjacent/2 (next_to in either direction), is_capped_by/3, threaded_only/1.
; Fluents: loc/2, in_hand/2, in_assembly/1 (beams and pegs), fastened/3, misaligned/1,
;   and hand_empty/1, true exactly when the robot holds nothing (kept by the effects
;   rather than derived: with a derived 'holding', Fast Downward took over 120 s on D4
;   instead of 2 s).
; Actions: move(R,P), pick_up(R,T), putdown(R,T), assemble(R,B), fasten(R,M,F,P), push(R,B).

(define (domain beams-coarse)
  (:requirements :adl :derived-predicates)
  (:types robot place item - object
          beam peg - item)
  (:constants assembly_area - place)
  (:predicates
    (base ?b - item)
    (adjacent ?a - place ?b - place)
    (is_capped_by ?b1 - beam ?b2 - beam ?b3 - beam)
    (threaded_only ?b - beam)
    (fits_into ?m - beam ?f - beam)
    (fits_through ?m - beam ?f - beam)
    (peg_for ?p - peg ?m - beam ?f - beam)
    (loc ?o - object ?p - place)
    (in_hand ?r - robot ?t - item)
    (in_assembly ?x - item)
    (fastened ?m - beam ?f - beam ?p - peg)
    (misaligned ?b - beam)
    (hand_empty ?r - robot)
    ; derived
    (supported ?b - beam)
    (enclosed ?b - beam)
    (blocked ?b - beam)
    (placeable ?b - beam)
    (misaligned_any))

  ; -- beams/sequencing.lp --------------------------------------------------
  (:derived (supported ?b1 - beam)
    (exists (?b2 - beam)
      (and (in_assembly ?b2)
           (or (fits_into ?b1 ?b2) (fits_into ?b2 ?b1) (fits_through ?b1 ?b2)
               (and (fits_through ?b2 ?b1) (threaded_only ?b1))))))
  ; both beams that would cap its ends are in: it can no longer be inserted
  (:derived (enclosed ?b1 - beam)
    (exists (?b2 - beam ?b3 - beam)
      (and (is_capped_by ?b1 ?b2 ?b3) (in_assembly ?b2) (in_assembly ?b3))))
  (:derived (blocked ?b - beam)
    (or (enclosed ?b)
        ; a beam that another passes through must come first, unless it is threaded on
        (exists (?m - beam)
          (and (fits_through ?m ?b) (in_assembly ?m) (or (not (threaded_only ?b)) (enclosed ?m))))
        ; a capping beam waits for every beam it caps
        (exists (?b2 - beam ?b3 - beam)
          (and (is_capped_by ?b2 ?b ?b3) (in_assembly ?b3) (not (in_assembly ?b2))))))
  (:derived (placeable ?b - beam)
    (and (not (in_assembly ?b)) (supported ?b) (not (blocked ?b))))

  ; -- beams/coarse.lp ------------------------------------------------------
  (:derived (misaligned_any) (exists (?b - beam) (misaligned ?b)))

  ; things in hand move with the robot; an assembled thing in hand pins it
  (:action move
    :parameters (?r - robot ?to - place)
    :precondition (and (exists (?from - place) (and (loc ?r ?from) (adjacent ?from ?to)))
                       (not (exists (?t - item) (and (in_hand ?r ?t) (in_assembly ?t)))))
    :effect (and (loc ?r ?to)
                 (forall (?p - place) (when (and (loc ?r ?p) (not (= ?p ?to))) (not (loc ?r ?p))))
                 (forall (?t - item) (when (in_hand ?r ?t) (loc ?t ?to)))
                 (forall (?t - item ?p - place)
                   (when (and (in_hand ?r ?t) (loc ?t ?p) (not (= ?p ?to))) (not (loc ?t ?p))))))

  (:action pick_up
    :parameters (?r - robot ?t - item)
    :precondition (and (not (base ?t))
                       (exists (?p - place) (and (loc ?r ?p) (loc ?t ?p)))
                       (hand_empty ?r)
                       (not (in_assembly ?t)))
    :effect (and (in_hand ?r ?t) (not (hand_empty ?r))))

  ; outside the assembly area things rest anywhere; inside only once assembled
  (:action putdown
    :parameters (?r - robot ?t - item)
    :precondition (and (in_hand ?r ?t)
                       (or (not (loc ?r assembly_area)) (in_assembly ?t)))
    :effect (and (not (in_hand ?r ?t)) (hand_empty ?r)))

  ; inserting a beam knocks the other loose beams out of place
  (:action assemble
    :parameters (?r - robot ?b - beam)
    :precondition (and (in_hand ?r ?b) (loc ?r assembly_area) (placeable ?b) (not (misaligned_any)))
    :effect (and (in_assembly ?b)
                 (forall (?x - beam) (when (and (in_assembly ?x) (not (base ?x))) (misaligned ?x)))))

  (:action fasten
    :parameters (?r - robot ?m - beam ?f - beam ?p - peg)
    :precondition (and (peg_for ?p ?m ?f) (in_hand ?r ?p) (loc ?r assembly_area)
                       (in_assembly ?m) (in_assembly ?f)
                       (not (misaligned ?m)) (not (misaligned ?f)))
    :effect (and (fastened ?m ?f ?p) (in_assembly ?p) (not (in_hand ?r ?p)) (hand_empty ?r)))

  (:action push
    :parameters (?r - robot ?b - beam)
    :precondition (and (misaligned ?b) (loc ?r assembly_area) (hand_empty ?r))
    :effect (not (misaligned ?b))))
