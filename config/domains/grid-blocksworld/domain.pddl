; TMKit-style blocksworld on a grid of table locations, with an object-valued POSITION
; fluent (as the Baxter Sussman task of TMKit): each block is at a table location or on
; another block; a held block has no position (undefined). Four operators.
;
; Facts the domain semantics produce for a scene (locations are named after the surface
; and the grid cell, SURFACE__i__j):
;   (= (POSITION block_a) front_table__0__1)   a block on a table cell or on a block
;   (CLEAR x)                                   nothing on block or cell x
;   (HANDEMPTY) / (HOLDING block_a)
(define (domain grid-blocksworld)
  (:requirements :typing :object-fluents :negative-preconditions :equality)
  (:types BLOCK LOCATION - SUPPORT)
  (:predicates
    (CLEAR ?s - SUPPORT)
    (HOLDING ?b - BLOCK)
    (HANDEMPTY))
  (:functions
    (POSITION ?b - BLOCK) - SUPPORT)
  (:action PICK-UP
    :parameters (?b - BLOCK ?l - LOCATION)
    :precondition (and (HANDEMPTY) (CLEAR ?b) (= (POSITION ?b) ?l))
    :effect (and (not (HANDEMPTY)) (not (CLEAR ?b)) (HOLDING ?b) (CLEAR ?l)
                 (assign (POSITION ?b) undefined)))
  (:action PUT-DOWN
    :parameters (?b - BLOCK ?l - LOCATION)
    :precondition (and (HOLDING ?b) (CLEAR ?l))
    :effect (and (HANDEMPTY) (CLEAR ?b) (not (HOLDING ?b)) (not (CLEAR ?l))
                 (assign (POSITION ?b) ?l)))
  (:action STACK
    :parameters (?b - BLOCK ?c - BLOCK)
    :precondition (and (HOLDING ?b) (CLEAR ?c) (not (= ?b ?c)))
    :effect (and (HANDEMPTY) (CLEAR ?b) (not (HOLDING ?b)) (not (CLEAR ?c))
                 (assign (POSITION ?b) ?c)))
  (:action UNSTACK
    :parameters (?b - BLOCK ?c - BLOCK)
    :precondition (and (HANDEMPTY) (CLEAR ?b) (= (POSITION ?b) ?c))
    :effect (and (not (HANDEMPTY)) (not (CLEAR ?b)) (HOLDING ?b) (CLEAR ?c)
                 (assign (POSITION ?b) undefined))))
