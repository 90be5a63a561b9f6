; antplan blockworld: one robot with one gripper moves between places (the locations and its
; start) and picks and places blocks; at most one block per location. move costs come from the
; environment's roadmap (a metric); pick and place cost 100 each (the paper, Listing 1).
; The type of places is called spot: "place" is the name of an action, and a name used as both a
; type and an action is refused by some PDDL tools (e.g. unified-planning's reader).
(define (domain antplan-blockworld)
  (:requirements :strips :typing :action-costs)
  (:types spot block region - object
          location - spot)
  (:predicates
    (robot-at ?p - spot)
    (hand-empty)
    (holding ?b - block)
    (at ?b - block ?l - location)
    (free ?l - location)
    (loc-in-region ?l - location ?r - region)
    (in-region ?b - block ?r - region))
  (:functions
    (move-cost ?from - spot ?to - spot) - number
    (total-cost) - number)
  (:action move
    :parameters (?from - spot ?to - spot)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (move-cost ?from ?to))))
  (:action pick
    :parameters (?b - block ?l - location ?r - region)
    :precondition (and (robot-at ?l) (hand-empty) (at ?b ?l) (loc-in-region ?l ?r))
    :effect (and (holding ?b) (not (hand-empty)) (not (at ?b ?l)) (free ?l)
                 (not (in-region ?b ?r))
                 (increase (total-cost) 100)))
  (:action place
    :parameters (?b - block ?l - location ?r - region)
    :precondition (and (robot-at ?l) (holding ?b) (free ?l) (loc-in-region ?l ?r))
    :effect (and (at ?b ?l) (not (free ?l)) (in-region ?b ?r) (hand-empty)
                 (not (holding ?b))
                 (increase (total-cost) 100))))
