; The worked example's task domain: objects on places, one hand.
(define (domain coaster)
  (:requirements :typing)
  (:types OBJECT PLACE)
  (:predicates (AT ?o - OBJECT ?p - PLACE) (HOLDING ?o - OBJECT) (HANDEMPTY) (FREE ?p - PLACE))
  (:action PICK
    :parameters (?o - OBJECT ?p - PLACE)
    :precondition (and (HANDEMPTY) (AT ?o ?p))
    :effect (and (not (HANDEMPTY)) (not (AT ?o ?p)) (HOLDING ?o) (FREE ?p)))
  (:action PLACE
    :parameters (?o - OBJECT ?p - PLACE)
    :precondition (and (HOLDING ?o) (FREE ?p))
    :effect (and (HANDEMPTY) (not (HOLDING ?o)) (AT ?o ?p) (not (FREE ?p)))))
