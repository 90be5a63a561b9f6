; antplan blockworld: one robot with one gripper moves between places (the locations and its
; start) and picks and places blocks; at most one block per location. move costs come from the
; environment's roadmap (a metric); pick and place cost 100 each (the paper, Listing 1).
(define (domain antplan-blockworld)
  (:requirements :strips :typing :action-costs)
  (:types place block region - object
          location - place)
  (:predicates
    (robot-at ?p - place)
    (hand-empty)
    (holding ?b - block)
    (at ?b - block ?l - location)
    (free ?l - location)
    (loc-in-region ?l - location ?r - region)
    (in-region ?b - block ?r - region))
  (:functions
    (move-cost ?from - place ?to - place) - number
    (total-cost) - number)
  (:action move
    :parameters (?from - place ?to - place)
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
