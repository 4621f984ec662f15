; Setting a table with a two-armed robot (the seed's running example): glasses and bowls
; go from shelf slots to the spots of place settings. Each arm holds one item at a time.
;
; Facts the domain semantics (semantics.py) produce for a scene:
;   (AT glass_a left_shelf_slot_0)   an item standing on a spot
;   (CLEAR left_setting_glass)       nothing on a spot
;   (HOLDING left glass_a) / (HANDEMPTY left)
;   (REACHES left left_shelf_slot_0) static: the arm can work at the spot
;   (FITS glass_a left_setting_glass) static: the item may stand there (shelf slots take
;                                     any item, a glass spot a glass, a bowl spot a bowl)
(define (domain table-setting)
  (:requirements :typing :negative-preconditions)
  (:types GLASS BOWL - ITEM
          ARM LOCATION)
  (:predicates
    (AT ?o - ITEM ?l - LOCATION)
    (CLEAR ?l - LOCATION)
    (HOLDING ?a - ARM ?o - ITEM)
    (HANDEMPTY ?a - ARM)
    (REACHES ?a - ARM ?l - LOCATION)
    (FITS ?o - ITEM ?l - LOCATION))
  (:action PICK
    :parameters (?a - ARM ?o - ITEM ?l - LOCATION)
    :precondition (and (HANDEMPTY ?a) (AT ?o ?l) (REACHES ?a ?l))
    :effect (and (not (HANDEMPTY ?a)) (HOLDING ?a ?o) (not (AT ?o ?l)) (CLEAR ?l)))
  (:action PLACE
    :parameters (?a - ARM ?o - ITEM ?l - LOCATION)
    :precondition (and (HOLDING ?a ?o) (CLEAR ?l) (REACHES ?a ?l) (FITS ?o ?l))
    :effect (and (HANDEMPTY ?a) (not (HOLDING ?a ?o)) (AT ?o ?l) (not (CLEAR ?l)))))
